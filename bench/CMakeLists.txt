# Benchmarks: each target prints its figures; bench/RESULTS.md records them.

# Recording files: chunk size, compression, fdatasync cadence, per-format read/write.
add_executable(recording_bench recording_bench.cpp)
target_link_libraries(recording_bench PRIVATE damprig::acquisition fmt::fmt damprig::warnings)

# Analysis: the whole chung2023 procedure on a 20 s trial and on one hour (bench/analysis_bench.sh).
add_executable(analysis_bench analysis_bench.cpp)
target_link_libraries(analysis_bench PRIVATE damprig::analysis damprig::warnings)

# Particle-damper DEM: particle-steps/s and observables on a damper scene (bench/liggghts/ runs
# the LIGGGHTS peer on the same file).
add_executable(dem_bench dem_bench.cpp)
target_link_libraries(dem_bench PRIVATE damprig::damper damprig::scene fmt::fmt damprig::warnings)

# Gear model: CPU/wall time per simulated second per integrator setting, with the housing-RMS
# error against a DP45 reference from the same run.
add_executable(model_bench model_bench.cpp)
target_link_libraries(model_bench PRIVATE damprig::gear damprig::warnings)

# Recorder: pool driver -> ring -> HDF5 as fast as possible, against RecordingWriter alone and
# a bare HDF5 append of the same blocks; loss at 1000x real time; CPU use at the real rate.
add_executable(recorder_bench recorder_bench.cpp)
target_link_libraries(recorder_bench PRIVATE damprig::acquisition damprig_hdf5 damprig::warnings)

# Calibration: the GP-emulator search against a brute-force simulator grid on the analytic rig.
add_executable(calib_bench calib_bench.cpp)
target_link_libraries(calib_bench PRIVATE damprig::calibration damprig::warnings)

# The shared thread pool: hand-off cost, and the DEM's holes on 1 and 2 threads.
add_executable(thread_bench thread_bench.cpp)
target_link_libraries(thread_bench PRIVATE damprig::damper fmt::fmt damprig::warnings)
