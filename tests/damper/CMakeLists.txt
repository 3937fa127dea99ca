damprig_test(damprig_damper_tests
  SOURCES dem_contact_law_test.cpp dem_damper_model_test.cpp dem_simulation_test.cpp
          dem_particle_damper_test.cpp dem_selector_test.cpp dem_test_support.cpp
  DEPS damprig::damper)
