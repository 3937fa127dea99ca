damprig_test(damprig_gear_tests
  SOURCES scene_spec_test.cpp gear_geometry_test.cpp mesh_stiffness_test.cpp structure_test.cpp
          anti_alias_filter_test.cpp model_test.cpp simulation_test.cpp
  DEPS damprig::gear Eigen3::Eigen)
