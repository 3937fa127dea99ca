# damprig::acquisition — recording file formats (HDF5 record of truth, WAV/FLAC, CSV),
# the streaming SWMR writer and the deterministic signal generator.
damprig_library(acquisition
  SOURCES
    src/channel_summary.cpp
    src/h5_support.cpp
    src/hdf5_recording.cpp
    src/recording_writer.cpp
    src/sidecar.cpp
    src/sndfile_recording.cpp
    src/csv_recording.cpp
    src/recording_io.cpp
    src/signal_generator.cpp
  DEPS damprig::common
  PRIVATE_DEPS damprig_hdf5 PkgConfig::SNDFILE nlohmann_json::nlohmann_json fmt::fmt
    Threads::Threads)
