# kiwi_add_test_program(NAME SOURCES ... LIBRARIES ...)
#
# Builds one CppUTest runner per test program (host_tests/runner_main.cpp) and
# registers every TEST_GROUP found in its sources as its own CTest test, run
# with CppUTest's strict group filter (-sg), so ctest reports each group.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPPUTEST REQUIRED IMPORTED_TARGET cpputest)
# Under clang's ASan, its leak checker replaces CppUTest's (both would define
# operator new); CppUTest's header refuses to build otherwise.
if(KIWI_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  set_property(TARGET PkgConfig::CPPUTEST APPEND PROPERTY INTERFACE_COMPILE_DEFINITIONS
               CPPUTEST_MEM_LEAK_DETECTION_DISABLED)
endif()

function(kiwi_add_test_program name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBRARIES;LABELS" ${ARGN})
  add_executable(${name} ${PROJECT_SOURCE_DIR}/host_tests/runner_main.cpp ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE PkgConfig::CPPUTEST kiwi_warnings ${ARG_LIBRARIES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/host_tests/support)
  set(groups "")
  foreach(source IN LISTS ARG_SOURCES)
    file(STRINGS ${source} lines REGEX "^TEST_GROUP(_BASE)?\\(")
    foreach(line IN LISTS lines)
      string(REGEX REPLACE "^TEST_GROUP(_BASE)?\\(([A-Za-z0-9_]+).*" "\\2" group "${line}")
      list(APPEND groups ${group})
    endforeach()
  endforeach()
  list(REMOVE_DUPLICATES groups)
  if(NOT groups)
    message(FATAL_ERROR "${name}: no TEST_GROUP in ${ARG_SOURCES}")
  endif()
  foreach(group IN LISTS groups)
    add_test(NAME ${name}.${group} COMMAND ${name} -sg ${group} -v)
    set_tests_properties(${name}.${group} PROPERTIES
      LABELS "unit;${ARG_LABELS}" FAIL_REGULAR_EXPRESSION "Errors \\(;0 tests ran")
  endforeach()
endfunction()
