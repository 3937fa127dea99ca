# The git hash is taken at configure time; a tree without git reports "unknown".
execute_process(COMMAND git rev-parse --short=12 HEAD
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
  OUTPUT_VARIABLE DAMPRIG_GIT_HASH OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT DAMPRIG_GIT_HASH)
  set(DAMPRIG_GIT_HASH "unknown")
endif()
