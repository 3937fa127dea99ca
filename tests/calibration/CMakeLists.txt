damprig_test(damprig_calibration_tests
  SOURCES parameter_test.cpp design_test.cpp gaussian_process_test.cpp cokriging_test.cpp sha256_test.cpp
          evaluation_log_test.cpp synthetic_simulator_test.cpp
  DEPS damprig::calibration nlohmann_json::nlohmann_json)
# The whole searches (design, emulator, posterior, resume, threads) take a minute each under
# the sanitizers and exercise the same code as the CLI calibration tests, which do run there.
damprig_test(damprig_calibration_search_tests
  SOURCES calibrator_test.cpp two_level_test.cpp
  DEPS damprig::calibration nlohmann_json::nlohmann_json
  LABELS slow)
# The MPI transport: the same calibration under `mpirun -np 2` equals the threaded run.
if(MPI_CXX_FOUND)
  find_program(DAMPRIG_MPIRUN NAMES mpirun mpiexec)
  if(DAMPRIG_MPIRUN)
    add_test(NAME calibration_mpi_equals_threads
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi_check.sh $<TARGET_FILE:damprig> ${PROJECT_SOURCE_DIR}
              ${CMAKE_CURRENT_BINARY_DIR}/mpi_check /usr/bin/python3)
    set_tests_properties(calibration_mpi_equals_threads PROPERTIES LABELS mpi TIMEOUT 300)
    add_test(NAME identify_mpi_equals_threads
      COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/identify_mpi_check.sh $<TARGET_FILE:damprig>
              ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/identify_mpi_check /usr/bin/python3)
    set_tests_properties(identify_mpi_equals_threads PROPERTIES LABELS mpi TIMEOUT 300)
  endif()
endif()
# Known truth through the whole chain: rig:// campaign -> campaign.json -> calibrate.
add_test(NAME calibration_rig_known_truth
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/rig_truth_check.sh $<TARGET_FILE:damprig> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/rig_truth /usr/bin/python3)
set_tests_properties(calibration_rig_known_truth PROPERTIES LABELS slow TIMEOUT 900)
# The same at the DEM level: restitution and friction, two levels, recorded at 2D DEM.
add_test(NAME calibration_two_level_rig
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/two_level_rig_check.sh $<TARGET_FILE:damprig> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/two_level_rig /usr/bin/python3)
set_tests_properties(calibration_two_level_rig PROPERTIES LABELS slow TIMEOUT 900)
