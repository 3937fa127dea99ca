# damprig::calibration — fits bead restitution and friction to measured features through a
# Gaussian-process emulator of an abstract simulator; the rig simulator wires in the gear
# model, the particle damper and the analysis when those targets exist.
set(DAMPRIG_CALIBRATION_SOURCES
  src/parameter.cpp
  src/features.cpp
  src/design.cpp
  src/gaussian_process.cpp
  src/evaluation_log.cpp
  src/evaluator.cpp
  src/posterior.cpp
  src/calibrator.cpp
  src/result_json.cpp
  src/sha256.cpp
  src/synthetic_simulator.cpp
  src/scene_simulator.cpp
  src/recording_features.cpp)
set(DAMPRIG_CALIBRATION_DEPS damprig::common)
foreach(dep model analysis model_dem)
  if(TARGET damprig_${dep})
    list(APPEND DAMPRIG_CALIBRATION_DEPS damprig::${dep})
  endif()
endforeach()

# The rig simulator needs the gear model, the damper DEM and the analysis.
if(TARGET damprig_model AND TARGET damprig_model_dem AND TARGET damprig_analysis)
  list(APPEND DAMPRIG_CALIBRATION_SOURCES src/rig_scene.cpp)
  set(DAMPRIG_CALIBRATION_RIG ON)
endif()

# The MPI transport is a small optional source; MPI never appears in a public header.
if(MPI_CXX_FOUND)
  list(APPEND DAMPRIG_CALIBRATION_SOURCES src/mpi_transport.cpp)
else()
  list(APPEND DAMPRIG_CALIBRATION_SOURCES src/mpi_transport_none.cpp)
endif()

damprig_library(calibration
  SOURCES ${DAMPRIG_CALIBRATION_SOURCES}
  DEPS ${DAMPRIG_CALIBRATION_DEPS}
  PRIVATE_DEPS Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt Threads::Threads)
if(DAMPRIG_CALIBRATION_RIG)
  target_compile_definitions(damprig_calibration PRIVATE DAMPRIG_HAVE_RIG)
endif()
if(MPI_CXX_FOUND)
  target_link_libraries(damprig_calibration PRIVATE MPI::MPI_CXX)
  target_compile_definitions(damprig_calibration PRIVATE DAMPRIG_HAVE_MPI)
endif()
