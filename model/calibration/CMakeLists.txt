# damprig::calibration — fits bead restitution and friction to measured features through a
# Gaussian-process emulator of an abstract simulator; the rig simulator runs scenes
# (damprig::scene) and reduces them with the analysis.
set(DAMPRIG_CALIBRATION_SOURCES
  src/parameter.cpp
  src/features.cpp
  src/design.cpp
  src/gaussian_process.cpp
  src/cokriging.cpp
  src/propose.cpp
  src/evaluation_log.cpp
  src/evaluator.cpp
  src/posterior.cpp
  src/calibrator.cpp
  src/result_json.cpp
  src/sha256.cpp
  src/synthetic_simulator.cpp
  src/scene_simulator.cpp
  src/recording_features.cpp
  src/rig_simulator.cpp
  src/structure_simulator.cpp)

# The MPI transport is a small optional source; MPI never appears in a public header.
if(MPI_CXX_FOUND)
  list(APPEND DAMPRIG_CALIBRATION_SOURCES src/mpi_transport.cpp)
else()
  list(APPEND DAMPRIG_CALIBRATION_SOURCES src/mpi_transport_none.cpp)
endif()

damprig_library(calibration
  SOURCES ${DAMPRIG_CALIBRATION_SOURCES}
  DEPS damprig::common damprig::gear damprig::damper damprig::scene damprig::analysis
  PRIVATE_DEPS Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt Threads::Threads)
if(MPI_CXX_FOUND)
  target_link_libraries(damprig_calibration PRIVATE MPI::MPI_CXX)
  target_compile_definitions(damprig_calibration PRIVATE DAMPRIG_HAVE_MPI)
endif()
