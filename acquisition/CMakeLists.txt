# damprig::acquisition — recording file formats (HDF5 record of truth, WAV/FLAC, CSV, MAT;
# UFF58 read),
# the streaming SWMR writer, the deterministic signal generator, the drivers (siggen, file,
# udp, alsa), the recorder and the campaign protocol.
damprig_library(acquisition
  SOURCES
    src/block_table.cpp
    src/channel_summary.cpp
    src/h5_support.cpp
    src/hdf5_recording.cpp
    src/hdf5_foreign.cpp
    src/table_io.cpp
    src/recording_writer.cpp
    src/sidecar.cpp
    src/sndfile_recording.cpp
    src/csv_recording.cpp
    src/mat_recording.cpp
    src/uff_recording.cpp
    src/recording_io.cpp
    src/recover.cpp
    src/signal_generator.cpp
    src/sensor_frame.cpp
    src/sequence_tracker.cpp
    src/udp_sensor.cpp
    src/alsa_driver.cpp
    src/drivers.cpp
    src/recorder.cpp
    src/campaign.cpp
  DEPS damprig::common
  PRIVATE_DEPS damprig_hdf5 PkgConfig::SNDFILE PkgConfig::MATIO PkgConfig::ALSA ZLIB::ZLIB nlohmann_json::nlohmann_json fmt::fmt
    Threads::Threads)
