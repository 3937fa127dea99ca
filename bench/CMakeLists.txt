# Benchmarks: each target prints its figures; bench/RESULTS.md records them.

# Recording files: chunk size, compression, fdatasync cadence, per-format read/write.
if(TARGET damprig_acquisition)
  add_executable(recording_bench recording_bench.cpp)
  target_link_libraries(recording_bench PRIVATE damprig::acquisition fmt::fmt damprig::warnings)
endif()
