damprig_test(damprig_scene_tests
  SOURCES coupled_scene_test.cpp damper_convergence_test.cpp
  DEPS damprig::scene damprig::simulated_rig)
