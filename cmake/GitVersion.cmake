# Run at build time (cmake -P): writes OUT (a one-line header defining NGDF_VERSION_STRING) from
# `git describe --always --dirty` of SOURCE_DIR, rewriting it only when the text changes, so a
# build after a commit stamps the binaries with that commit and an unchanged tree recompiles nothing.
execute_process(COMMAND git describe --always --dirty
  WORKING_DIRECTORY ${SOURCE_DIR} OUTPUT_VARIABLE describe
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT describe)
  set(describe "no git")
endif()
set(text "#define NGDF_VERSION_STRING \"${VERSION} (git ${describe})\"\n")
if(EXISTS ${OUT})
  file(READ ${OUT} old)
endif()
if(NOT "${old}" STREQUAL "${text}")
  file(WRITE ${OUT} "${text}")
endif()
