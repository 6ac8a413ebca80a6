cmake_minimum_required(VERSION 3.25)
project(kiwidrive VERSION 0.1.0 DESCRIPTION "Motor-controller firmware for three-omni-wheel robots"
        LANGUAGES C CXX ASM)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# A compiler cache where one is installed (scripts/setup installs ccache): a
# second build of the same tree on the same machine is mostly cache hits.
# CCACHE_DISABLE=1 builds cold.
find_program(KIWI_CCACHE ccache)
if(KIWI_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_C_COMPILER_LAUNCHER ${KIWI_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${KIWI_CCACHE})
endif()

# Which board the firmware is built for: "host" (Linux process, SocketCAN) or a
# directory under boards/ when cross-compiling.
set(KIWI_BOARD "host" CACHE STRING "Board under boards/ to build the firmware for")
if(CMAKE_CROSSCOMPILING)
  if(KIWI_BOARD STREQUAL "host")
    message(FATAL_ERROR "Cross-compiling needs a target board: -DKIWI_BOARD=<dir under boards/>")
  endif()
  include(${PROJECT_SOURCE_DIR}/boards/${KIWI_BOARD}/board.cmake)
  add_compile_options(${KIWI_BOARD_CPU_FLAGS})
  add_link_options(${KIWI_BOARD_CPU_FLAGS})
endif()

option(KIWI_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(KIWI_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

include(cmake/KiwiWarnings.cmake)
include(cmake/KiwiHostTools.cmake)

# The host's numeric code that must run fast even in a Debug build (the gain
# design's searches, the closed-loop simulations): -O2, or -O1 under the
# sanitizers, where -O2 takes a third more compile time (ASan instruments
# everything the inliner made) for little gain in the tests' run time.
if(KIWI_SANITIZE)
  set(KIWI_NUMERIC_OPT -O1)
else()
  set(KIWI_NUMERIC_OPT -O2)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# One alignment setting for every translation unit, host and target alike.
add_library(kiwi_eigen INTERFACE)
target_link_libraries(kiwi_eigen INTERFACE Eigen3::Eigen)
target_compile_definitions(kiwi_eigen INTERFACE EIGEN_MAX_STATIC_ALIGN_BYTES=16
                           $<$<BOOL:${CMAKE_CROSSCOMPILING}>:EIGEN_NO_MALLOC EIGEN_NO_IO>)

enable_testing()

# Layers, lowest first; no layer reaches upward.
add_subdirectory(hal)
add_subdirectory(model)
add_subdirectory(control)
add_subdirectory(boards)
add_subdirectory(firmware)

option(KIWI_HOST_TESTS "Build the host tests (needs CppUTest); off in the demo preset" ON)
if(NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(ident)  # host-only identification library; the firmware never links it
  add_subdirectory(tools)
  if(KIWI_HOST_TESTS)
    add_subdirectory(host_tests)
  endif()
endif()

# After every target: firmware links runtime control code only (architecture tests).
include(cmake/KiwiArchitecture.cmake)
