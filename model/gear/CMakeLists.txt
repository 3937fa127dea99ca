# damprig::gear: scene spec -> compiled gear-pair model -> state, integrators, outputs.
# Uses the analysis library for its one Butterworth design (the DAQ anti-alias model).
damprig_library(gear
  SOURCES
    src/scene_spec.cpp
    src/gear_geometry.cpp
    src/mesh_stiffness.cpp
    src/anti_alias_filter.cpp
    src/model.cpp
    src/frf.cpp
    src/state.cpp
    src/simulation.cpp
    src/harmonics.cpp
    src/convergence.cpp
  DEPS damprig::common damprig::analysis
  PRIVATE_DEPS Eigen3::Eigen fmt::fmt)
