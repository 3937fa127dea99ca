# The damprig CLI: wiring only. Each subcommand is one cmd_<name>.cpp that registers itself
# with DAMPRIG_COMMAND; logic belongs in the libraries.
file(GLOB DAMPRIG_CLI_COMMANDS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_executable(damprig main.cpp cli_support.cpp cli_progress.cpp cli_drivers.cpp cli_inputs.cpp cli_outputs.cpp cli_measured.cpp
  ${DAMPRIG_CLI_COMMANDS})
target_link_libraries(damprig PRIVATE damprig::common CLI11::CLI11 nlohmann_json::nlohmann_json
  fmt::fmt Threads::Threads damprig::warnings)
target_link_libraries(damprig PRIVATE damprig::acquisition damprig::analysis damprig::report
  damprig::gear damprig::damper damprig::scene damprig::simulated_rig damprig::calibration damprig::validation)
# The command files compile in batches (unity build): each of them spends most of its 20-45 s
# instantiating the same CLI11, json and fmt code, which a batch does once (the CLI's build
# CPU time fell from about 570 s to 180 s). Helpers in a command file's anonymous namespace
# must therefore have names of their own.
set_target_properties(damprig PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
