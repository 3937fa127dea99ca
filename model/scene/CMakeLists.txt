# damprig::scene: a scene compiled once (gear model + the damper of its holes at the chosen
# level) and run by one path: the two-way coupling, damper convergence sweeps, `damprig dem`.
damprig_library(scene
  SOURCES src/coupled_scene.cpp src/damper_convergence.cpp src/dem_run.cpp
  DEPS damprig::common damprig::gear damprig::damper
  PRIVATE_DEPS fmt::fmt)
