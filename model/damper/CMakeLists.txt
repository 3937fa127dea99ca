# damprig::damper: the particle damper on its own: contact laws, the rotating-cavity DEM and
# its energy audit, the reduced-order ladder (locked bed ... dem3d) and the level selector.
# Knows nothing of the gear model; damprig::scene couples the two.
damprig_library(damper
  SOURCES src/dem_contact_law.cpp src/dem_damper_spec.cpp src/dem_damper_model.cpp
          src/dem_state.cpp src/dem_gear_body_motion.cpp src/dem_simulation.cpp
          src/dem_particle_damper.cpp src/dem_selector.cpp
  DEPS damprig::common
  PRIVATE_DEPS Eigen3::Eigen fmt::fmt)
# The level kernels live in the anonymous namespace of dem_particle_damper.cpp and the pimpl
# that holds them is defined there; GCC only accepts that in the file it compiles as the main
# source (-Wsubobject-linkage), so this file stays out of the unity batches.
set_source_files_properties(src/dem_particle_damper.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
