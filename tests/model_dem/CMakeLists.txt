damprig_test(damprig_model_dem_tests
  SOURCES dem_contact_law_test.cpp dem_damper_model_test.cpp dem_simulation_test.cpp
          dem_particle_damper_test.cpp dem_selector_test.cpp dem_test_support.cpp
          coupled_scene_test.cpp damper_convergence_test.cpp
  DEPS damprig::model_dem)
