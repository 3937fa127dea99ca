# One interface target carries the warning and sanitizer flags so every damprig target
# opts in the same way and third-party headers stay untouched.
add_library(damprig_warnings INTERFACE)
add_library(damprig::warnings ALIAS damprig_warnings)
target_compile_options(damprig_warnings INTERFACE -Wall -Wextra -Wpedantic)
if(DAMPRIG_WERROR)
  target_compile_options(damprig_warnings INTERFACE -Werror)
endif()
if(DAMPRIG_SANITIZE)
  target_compile_options(damprig_warnings INTERFACE
    -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(damprig_warnings INTERFACE -fsanitize=address,undefined)
endif()

# damprig_library(<folder> SOURCES ... DEPS ... PRIVATE_DEPS ...) declares damprig_<folder>
# with the alias damprig::<folder> and its public headers under include/damprig/<folder>.
function(damprig_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(damprig_${name} ${ARG_SOURCES})
  add_library(damprig::${name} ALIAS damprig_${name})
  target_include_directories(damprig_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(damprig_${name} PUBLIC ${ARG_DEPS} PRIVATE damprig::warnings ${ARG_PRIVATE_DEPS})
  set_target_properties(damprig_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()
