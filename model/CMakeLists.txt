# The model, in dependency order: gear and damper stand alone, scene couples them, the
# simulated rig, calibration and validation run scenes.
add_subdirectory(gear)
add_subdirectory(damper)
add_subdirectory(scene)
add_subdirectory(simulated_rig)
add_subdirectory(calibration)
add_subdirectory(validation)
