# Observer and control laws, pure C++ (no HAL, no OS), split by where they run:
#   runtime/  kiwi_control_runtime: the only control code firmware links
#   design/   kiwi_control_design: Riccati, LQR/Kalman, Q formats, gain files (host)
#   sim/      kiwi_control_sim: the simulated drivetrain and its H-bridges (host
#             and the emulated targets); kiwi_control_scenarios: the closed-loop
#             scenarios of kiwi-sim and the tests (host)
# cmake/KiwiArchitecture.cmake checks that no firmware target links more than runtime.
add_subdirectory(runtime)
if(NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(design)
endif()
add_subdirectory(sim)

# Gain sets compiled into the firmware, designed at build time by kiwi-gains
# from the parameter files and regenerated when a file changes:
#   #include "kiwi/control/gains/ethon_realistic_20khz.hpp"   (board, 20 kHz)
#   #include "kiwi/control/gains/ethon_realistic_1khz.hpp"    (HIL exchange rate)
# namespace kiwi::control::gains::<name>: float_gains(), kFixed, kControlPeriodS.
# A cross build cannot run a target binary: it uses the host build's kiwi-gains
# (scripts/test builds the host preset first) or, without one, builds kiwi-gains
# for the host as a separate project first.
if(NOT KIWI_GAINS_STANDALONE)
  set(KIWI_GAIN_SETS "ethon_realistic_20khz=ethon-realistic.csv@20000" "ethon_realistic_1khz=ethon-realistic.csv@1000"
      CACHE STRING "Compiled-in gain sets, NAME=PARAMETER_FILE@RATE_HZ")
  if(CMAKE_CROSSCOMPILING AND EXISTS ${KIWI_HOST_TOOLS_DIR}/tools/kiwi-gains/kiwi-gains)
    set(gains_tool ${KIWI_HOST_TOOLS_DIR}/tools/kiwi-gains/kiwi-gains)
    set(gains_tool_dependency ${gains_tool})
    message(STATUS "kiwi-gains: ${gains_tool}")
  elseif(CMAKE_CROSSCOMPILING)
    include(ExternalProject)
    set(gains_host_dir ${CMAKE_BINARY_DIR}/kiwi-gains-host)
    ExternalProject_Add(kiwi_gains_host
      SOURCE_DIR ${PROJECT_SOURCE_DIR}/tools/kiwi-gains
      BINARY_DIR ${gains_host_dir}
      CMAKE_ARGS -DCMAKE_BUILD_TYPE=Debug -DCMAKE_TOOLCHAIN_FILE=
      BUILD_ALWAYS ON
      INSTALL_COMMAND ""
      BUILD_BYPRODUCTS ${gains_host_dir}/kiwi-gains)
    set(gains_tool ${gains_host_dir}/kiwi-gains)
    set(gains_tool_dependency kiwi_gains_host)
  else()
    set(gains_tool $<TARGET_FILE:kiwi-gains>)
    set(gains_tool_dependency kiwi-gains)
  endif()
  set(gains_dir ${CMAKE_BINARY_DIR}/generated/control/include)
  set(gains_headers "")
  foreach(spec IN LISTS KIWI_GAIN_SETS)
    string(REGEX MATCH "^([a-z0-9_]+)=([^@]+)@([0-9]+)$" matched "${spec}")
    if(NOT matched)
      message(FATAL_ERROR "KIWI_GAIN_SETS entry '${spec}' is not NAME=PARAMETER_FILE@RATE_HZ")
    endif()
    set(name ${CMAKE_MATCH_1})
    set(params ${KIWI_MODEL_PARAMS_DIR}/${CMAKE_MATCH_2})
    set(header ${gains_dir}/kiwi/control/gains/${name}.hpp)
    add_custom_command(OUTPUT ${header}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${gains_dir}/kiwi/control/gains
      COMMAND ${gains_tool} --params ${params} --rate ${CMAKE_MATCH_3} --identifier ${name} --header ${header}
      DEPENDS ${gains_tool_dependency} ${params}
      COMMENT "Designing gain set ${name} from ${CMAKE_MATCH_2} at ${CMAKE_MATCH_3} Hz"
      VERBATIM)
    list(APPEND gains_headers ${header})
  endforeach()
  add_custom_target(kiwi_control_gains_generate DEPENDS ${gains_headers})
  add_library(kiwi_control_gains INTERFACE)
  target_include_directories(kiwi_control_gains INTERFACE ${gains_dir})
  target_link_libraries(kiwi_control_gains INTERFACE kiwi_control_runtime)
  add_dependencies(kiwi_control_gains kiwi_control_gains_generate)
endif()
