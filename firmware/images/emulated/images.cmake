# The emulated boards' images, one list for both QEMU boards:
#   kiwidrive-BOARD              the model self-test (main_selftest.cpp), and the
#                                same image built to fail;
#   kiwidrive-BOARD-closed-loop  the drive application against a plant simulated
#                                on the target (main_closed_loop.cpp), compared
#                                with the host's run and instruction-counted.
# kiwi_emulated_images(float|fixed) names the closed loop's controller.
# The closed loop is compared with the host's run of the same scenario
# (host_tests/boards/closed_loop_reference, from the host build in
# KIWI_HOST_TOOLS_DIR; scripts/test builds it first). Gains: the build's
# generated set (kiwi_control_gains, ethon-realistic at 20 kHz).
# Whole-tick instruction counts allowed (worst, mean), deterministic under
# -icount shift=0: the measured figures (docs/figures.md, "On target") + 10 %,
# so a regression fails ...closed-loop.instruction_ceiling, measured with every
# safety check on (the motor constants from the composition root). A change
# that costs instructions on purpose updates these and that table (scripts/figures).
set(KIWI_TICK_CEILING_float 1851 1777)  # measured: worst 1683, mean 1615 (+10 %)
set(KIWI_TICK_CEILING_fixed 7832 6205)  # measured: worst 7120, mean 5641 (+10 %)
# The worst CAN poll (frames in, telemetry out), the same way: measured + 10 %,
# at most the 2 000 a CAN poll may take beside the tick.
set(KIWI_CAN_POLL_CEILING_float 1569)  # measured: worst 1426
set(KIWI_CAN_POLL_CEILING_fixed 1963)  # measured: worst 1785

function(kiwi_emulated_images controller)
  set(here ${CMAKE_CURRENT_FUNCTION_LIST_DIR})
  set(image kiwidrive-${KIWI_BOARD})
  add_executable(${image} ${here}/main_selftest.cpp)
  target_include_directories(${image} PRIVATE ${PROJECT_SOURCE_DIR}/firmware/include)
  target_link_libraries(${image} PRIVATE kiwi_board kiwi_model_core kiwi_warnings)
  kiwi_firmware_image(${image})

  set(run_qemu ${PROJECT_SOURCE_DIR}/scripts/run-qemu ${KIWI_BOARD_QEMU_MACHINE})
  add_test(NAME ${image}.boot COMMAND ${run_qemu} $<TARGET_FILE:${image}>)
  set_tests_properties(${image}.boot PROPERTIES LABELS "target;qemu" TIMEOUT 120
                       PASS_REGULAR_EXPRESSION "selftest: passed")

  # The same image built to fail: proves a failing run fails the test.
  add_executable(${image}-forced-failure ${here}/main_selftest.cpp)
  target_compile_definitions(${image}-forced-failure PRIVATE KIWI_SELFTEST_FORCE_FAIL)
  target_include_directories(${image}-forced-failure PRIVATE ${PROJECT_SOURCE_DIR}/firmware/include)
  target_link_libraries(${image}-forced-failure PRIVATE kiwi_board kiwi_model_core kiwi_warnings)
  kiwi_firmware_image(${image}-forced-failure)
  add_test(NAME ${image}-forced-failure.boot_fails COMMAND ${run_qemu} $<TARGET_FILE:${image}-forced-failure>)
  set_tests_properties(${image}-forced-failure.boot_fails PROPERTIES LABELS "target;qemu" TIMEOUT 120 WILL_FAIL TRUE)
  add_test(NAME ${image}-forced-failure.exit_status_propagates
           COMMAND ${CMAKE_COMMAND} "-DCOMMAND=${PROJECT_SOURCE_DIR}/scripts/run-qemu|${KIWI_BOARD_QEMU_MACHINE}|$<TARGET_FILE:${image}-forced-failure>"
                   -DEXPECTED_STATUS=3 -P ${PROJECT_SOURCE_DIR}/cmake/expect_exit_status.cmake)
  set_tests_properties(${image}-forced-failure.exit_status_propagates PROPERTIES LABELS "target;qemu" TIMEOUT 120)

  if(NOT TARGET kiwi_firmware_app OR NOT TARGET kiwi_control_gains)
    return()
  endif()
  set(closed_loop ${image}-closed-loop)
  add_executable(${closed_loop} ${here}/main_closed_loop.cpp)
  target_include_directories(${closed_loop} PRIVATE ${here})
  target_link_libraries(${closed_loop} PRIVATE kiwi_board kiwi_firmware_app kiwi_firmware_text kiwi_control_gains kiwi_control_sim kiwi_eigen
                                               kiwi_warnings)
  target_compile_options(${closed_loop} PRIVATE ${KIWI_BOARD_APP_FLAGS})
  if(controller STREQUAL "fixed")
    target_compile_definitions(${closed_loop} PRIVATE KIWI_CLOSED_LOOP_FIXED)
  endif()
  kiwi_firmware_image(${closed_loop})
  # Its plant runs beside the application: the one image that may link kiwi_control_sim.
  set_target_properties(${closed_loop} PROPERTIES KIWI_SIMULATED_PLANT ON)

  set(reference ${KIWI_HOST_TOOLS_DIR}/host_tests/boards/closed_loop_reference)
  if(controller STREQUAL "fixed")
    set(comparison --exact)
  else()
    # Float: the target fuses multiply-adds (vfma), the host does not: 4-60x the
    # largest differences measured (docs/boards.md).
    set(comparison --tolerance speed=0.005,current=0.15,voltage=0.2,twist=0.0005)
  endif()
  set(log ${CMAKE_CURRENT_BINARY_DIR}/${closed_loop}.log)
  add_test(NAME ${closed_loop}.matches_host
           COMMAND ${KIWI_SYSTEM_PYTHON} ${here}/closed_loop/compare_trajectory.py
                   --target "${PROJECT_SOURCE_DIR}/scripts/run-qemu ${KIWI_BOARD_QEMU_MACHINE} $<TARGET_FILE:${closed_loop}>"
                   --reference "${reference} ${controller}" --target-log ${log} ${comparison})
  set_tests_properties(${closed_loop}.matches_host PROPERTIES LABELS "target;qemu" TIMEOUT 300
                       PASS_REGULAR_EXPRESSION "trajectories match" FAIL_REGULAR_EXPRESSION "DO NOT match"
                       FIXTURES_SETUP ${closed_loop}-run)
  # Reads the run's log (no second QEMU run).
  list(GET KIWI_TICK_CEILING_${controller} 0 worst_ceiling)
  list(GET KIWI_TICK_CEILING_${controller} 1 mean_ceiling)
  add_test(NAME ${closed_loop}.instruction_ceiling
           COMMAND ${KIWI_SYSTEM_PYTHON} ${here}/closed_loop/compare_trajectory.py
                   --check-log ${log} --worst-tick-ceiling ${worst_ceiling} --mean-tick-ceiling ${mean_ceiling}
                   --worst-can-poll-ceiling ${KIWI_CAN_POLL_CEILING_${controller}})
  set_tests_properties(${closed_loop}.instruction_ceiling PROPERTIES LABELS "target;qemu"
                       FIXTURES_REQUIRED ${closed_loop}-run)
  # Proves the comparison fails on a departing trajectory: the same run (its
  # log) with one wheel speed moved by 0.1 rad/s must not match.
  add_test(NAME ${closed_loop}.departure_is_detected
           COMMAND ${KIWI_SYSTEM_PYTHON} ${here}/closed_loop/compare_trajectory.py
                   --target "/bin/cat ${log}" --perturb-target --reference "${reference} ${controller}"
                   ${comparison})
  set_tests_properties(${closed_loop}.departure_is_detected PROPERTIES LABELS "target;qemu"
                       FIXTURES_REQUIRED ${closed_loop}-run PASS_REGULAR_EXPRESSION "trajectories DO NOT match")

  if(controller STREQUAL "fixed")
    set(check ${KIWI_SYSTEM_PYTHON} ${here}/../tick_disassembly_check.py --objdump ${KIWI_ARM_OBJDUMP}
              --elf $<TARGET_FILE:${closed_loop}>)
    add_test(NAME ${closed_loop}.tick_has_no_floating_point
             COMMAND ${check} --root "kiwi::closed_loop::fixed_point_observe(" --root "kiwi::closed_loop::fixed_point_control(")
    # The same check on the plant simulator's float step must find floating point.
    add_test(NAME ${closed_loop}.float_code_is_detected
             COMMAND ${check} --root "kiwi::control::PlantSimulator<float>::advance(" --expect-float)
    set_tests_properties(${closed_loop}.tick_has_no_floating_point ${closed_loop}.float_code_is_detected
                         PROPERTIES LABELS "target")
  endif()
endfunction()
