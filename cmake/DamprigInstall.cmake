# What `cmake --install BUILD --prefix P` puts where, and the Debian package `cpack -G DEB` makes
# of it (docs/user-guide.md "Install"):
#   P/bin/damprig                    the CLI (the libraries are static: nothing goes to P/lib)
#   P/share/damprig/configs/         the shipped scenes, dampers, campaigns, profiles, validations
#   P/share/damprig/web/             the report's PNG/SVG renderer and its playwright-core, which
#                                    `damprig report --png/--svg` finds beside the executable
#   P/share/doc/damprig/             README.md, CHANGELOG.md and docs/
# The HTML report's charting library and the chung2023 profile are compiled into the CLI, so
# nothing else is read at run time.
set(_datadir ${CMAKE_INSTALL_DATADIR}/damprig)
set(_docdir ${CMAKE_INSTALL_DATADIR}/doc/damprig)

install(TARGETS damprig RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/configs/ DESTINATION ${_datadir}/configs)

# The renderer (web/render_png.mjs, web/lib) and the one npm package it imports; uPlot and the
# report's own JS/CSS are inlined at build time (analysis/report/CMakeLists.txt).
install(FILES ${PROJECT_SOURCE_DIR}/web/render_png.mjs ${PROJECT_SOURCE_DIR}/web/package.json
  DESTINATION ${_datadir}/web)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/web/lib/ DESTINATION ${_datadir}/web/lib)
if(EXISTS ${PROJECT_SOURCE_DIR}/web/node_modules/playwright-core)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/web/node_modules/playwright-core/
    DESTINATION ${_datadir}/web/node_modules/playwright-core USE_SOURCE_PERMISSIONS)
else()
  message(WARNING "damprig install: web/node_modules/playwright-core is missing (scripts/setup.sh "
    "installs it); an installed `damprig report --png/--svg` will not run")
endif()

install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${_docdir})
if(EXISTS ${PROJECT_SOURCE_DIR}/CHANGELOG.md)
  install(FILES ${PROJECT_SOURCE_DIR}/CHANGELOG.md DESTINATION ${_docdir})
endif()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${_docdir}/docs)

# The Debian package: damprig_<version>_<arch>.deb, installing under /usr, its dependencies on
# the shared libraries (HDF5, FFTW, libsndfile, ALSA, ...) found by dpkg-shlibdeps.
set(DAMPRIG_PACKAGE_CONTACT "damprig maintainers <damprig-maintainers@example.org>"
  CACHE STRING "Maintainer of the Debian package (Name <email>)")
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME damprig)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "${DAMPRIG_PACKAGE_CONTACT}")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
  "toolkit for gear test rigs with particle dampers: record, analyse, simulate, calibrate")
set(CPACK_PACKAGE_DESCRIPTION
  "damprig records tri-axial accelerometer streams from gear test rigs without losing a sample
silently, reduces each run to RMS, spectra and gear-mesh orders as the published procedures do,
simulates the rig with an embedded gear-pair and particle-damper model, calibrates the beads'
restitution and friction against the measurements, and writes self-contained HTML reports.
The shipped configurations are in /usr/share/damprig/configs.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# Only `damprig report --png/--svg` runs them.
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "nodejs, chromium")
include(CPack)
