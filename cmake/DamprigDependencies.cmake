# Every dependency is a Debian -dev package installed by scripts/setup.sh.
find_package(PkgConfig REQUIRED)
# FFTW and libsndfile ship only pkg-config files on Debian.
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
pkg_check_modules(ALSA REQUIRED IMPORTED_TARGET alsa)
find_package(ZLIB REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C HL)
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(tomlplusplus REQUIRED CONFIG)
find_package(nlohmann_json REQUIRED CONFIG)
find_package(fmt REQUIRED CONFIG)
find_package(Threads REQUIRED)
find_package(MPI COMPONENTS CXX QUIET)

# HDF5's FindHDF5 gives variables, not a target: wrap them once.
if(NOT TARGET damprig_hdf5)
  add_library(damprig_hdf5 INTERFACE)
  target_include_directories(damprig_hdf5 SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
  target_link_libraries(damprig_hdf5 INTERFACE ${HDF5_LIBRARIES} ${HDF5_HL_LIBRARIES})
  target_compile_definitions(damprig_hdf5 INTERFACE ${HDF5_DEFINITIONS})
endif()

if(DAMPRIG_BUILD_TESTS)
  find_package(Catch2 2 REQUIRED CONFIG)
  include(Catch)
endif()
