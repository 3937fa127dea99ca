# The particle-damper DEM: contact laws, rotating-cavity DEM, energy audit, the reduced-order
# ladder and its selector. Linked into the gear model through ParticleDamper.
damprig_library(model_dem
  SOURCES src/coupled_scene.cpp src/dem_contact_law.cpp src/dem_damper_spec.cpp src/dem_damper_model.cpp
          src/dem_state.cpp src/dem_gear_body_motion.cpp src/dem_simulation.cpp
          src/dem_particle_damper.cpp src/dem_selector.cpp src/rig_driver.cpp src/damper_convergence.cpp
          src/dem_run.cpp
  DEPS damprig::common damprig::model
  PRIVATE_DEPS Eigen3::Eigen fmt::fmt)
