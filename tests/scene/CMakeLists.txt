damprig_test(damprig_scene_tests
  SOURCES coupled_scene_test.cpp damper_convergence_test.cpp scene_state_test.cpp
          scene_test_support.cpp
  DEPS damprig::scene damprig::simulated_rig damprig::calibration)
# The selector check runs a 3D DEM reference: seconds in Release, six minutes under ASan.
damprig_test(damprig_scene_slow_tests
  SOURCES selector_check_test.cpp dem_run_test.cpp scene_test_support.cpp
  DEPS damprig::scene
  LABELS slow)
