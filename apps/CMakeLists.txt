# The damprig CLI: wiring only. Each subcommand lives in cmd_<name>.cpp and is registered
# in main.cpp; logic belongs in the libraries.
add_executable(damprig main.cpp cli_support.cpp cmd_version.cpp ${DAMPRIG_CLI_SOURCES})
target_link_libraries(damprig PRIVATE damprig::common CLI11::CLI11 nlohmann_json::nlohmann_json
  fmt::fmt damprig::warnings)
foreach(lib acquisition analysis model)
  if(TARGET damprig_${lib})
    target_link_libraries(damprig PRIVATE damprig::${lib})
  endif()
endforeach()
