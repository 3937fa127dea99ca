# damprig::simulated_rig: the rig:// acquisition driver, a scene streamed block by block as a
# bench would deliver it (pacing, trial scatter), so recording runs with no hardware.
damprig_library(simulated_rig
  SOURCES src/rig_driver.cpp
  DEPS damprig::common damprig::scene
  PRIVATE_DEPS fmt::fmt)
