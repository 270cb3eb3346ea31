include(GNUInstallDirs)
set(NGDF_INSTALL_INCLUDEDIR ${CMAKE_INSTALL_INCLUDEDIR}/ngdf)
set(NGDF_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/ngdf)

# ngdf_add_library(NAME SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# One library per module folder; includes are rooted at the repository ("geometry/mesh.h") in the
# build tree and at <prefix>/include/ngdf once installed. ngdf_<module> is also ngdf::<module>,
# the name find_package(ngdf) gives it; `cmake --install` puts it in the ngdfTargets export.
function(ngdf_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  string(REGEX REPLACE "^ngdf_" "" short ${name})
  add_library(ngdf::${short} ALIAS ${name})
  set_target_properties(${name} PROPERTIES EXPORT_NAME ${short})
  target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                            $<INSTALL_INTERFACE:${NGDF_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  install(TARGETS ${name} EXPORT ngdfTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  get_filename_component(folder ${CMAKE_CURRENT_SOURCE_DIR} NAME)
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${NGDF_INSTALL_INCLUDEDIR}/${folder}
          FILES_MATCHING PATTERN "*.h")
endfunction()

# ngdf_add_test(NAME SOURCES ... DEPS ... [LABELS ...])
function(ngdf_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    NGDF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    NGDF_BINARY_DIR="${PROJECT_BINARY_DIR}")
  set(environment "")
  if(NGDF_SANITIZE STREQUAL "thread")
    set(environment "TSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/tsan.supp")
  elseif(NGDF_SANITIZE STREQUAL "address")
    set(environment "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp")
  endif()
  include(GoogleTest)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}" ENVIRONMENT "${environment}")
endfunction()
