# Host tests: one CppUTest program per layer, each TEST_GROUP its own CTest test.
include(${PROJECT_SOURCE_DIR}/cmake/KiwiCppUTest.cmake)

foreach(layer model control ident firmware boards hil fuzz python)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
    add_subdirectory(${layer})
  endif()
endforeach()

# Formatting is part of the build's contract: every tracked C++ file matches .clang-format.
find_program(CLANG_FORMAT clang-format)
if(CLANG_FORMAT)
  add_test(NAME format COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-format WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(format PROPERTIES LABELS "lint")
endif()
# scripts/lint's clang-tidy result cache reuses only clean results of unchanged input.
find_program(CLANG_TIDY clang-tidy)
if(CLANG_TIDY AND EXISTS /usr/bin/python3)
  add_test(NAME lint.tidy-cache COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/lint_tidy_cache_test.py
                                        ${PROJECT_SOURCE_DIR})
  set_tests_properties(lint.tidy-cache PROPERTIES LABELS "lint" TIMEOUT 300)
endif()
