# damprig::gear: scene spec -> compiled gear-pair model -> state, integrators, outputs.
damprig_library(gear
  SOURCES
    src/scene_spec.cpp
    src/gear_geometry.cpp
    src/mesh_stiffness.cpp
    src/anti_alias_filter.cpp
    src/model.cpp
    src/state.cpp
    src/simulator.cpp
    src/harmonics.cpp
    src/convergence.cpp
  DEPS damprig::common
  PRIVATE_DEPS Eigen3::Eigen fmt::fmt)
