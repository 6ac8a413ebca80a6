# Firmware images for the cross-compiled boards. Each board names its image's
# main in board.cmake (KIWI_BOARD_IMAGE_MAIN); the emulated boards default to
# the model self-test.
include(${PROJECT_SOURCE_DIR}/cmake/KiwiFirmwareImage.cmake)
set(image kiwidrive-${KIWI_BOARD})
if(NOT DEFINED KIWI_BOARD_IMAGE_MAIN)
  set(KIWI_BOARD_IMAGE_MAIN main_emulated.cpp)
endif()
add_executable(${image} ${KIWI_BOARD_IMAGE_MAIN})
target_include_directories(${image} PRIVATE ${PROJECT_SOURCE_DIR}/firmware/include)
target_link_libraries(${image} PRIVATE kiwi_board kiwi_model_core kiwi_warnings)
kiwi_firmware_image(${image})

# Flashing a real board: OpenOCD through the on-board ST-LINK (st-flash as fallback).
function(kiwi_flash_target name image)
  find_program(KIWI_OPENOCD openocd)
  find_program(KIWI_ST_FLASH st-flash)
  if(KIWI_OPENOCD)
    add_custom_target(${name}
      COMMAND ${KIWI_OPENOCD} ${KIWI_BOARD_OPENOCD_CONFIG} -c "program $<TARGET_FILE:${image}> verify reset exit"
      DEPENDS ${image} USES_TERMINAL COMMENT "Flashing ${image} with OpenOCD")
  elseif(KIWI_ST_FLASH)
    add_custom_target(${name}
      COMMAND ${KIWI_ST_FLASH} --reset write $<TARGET_FILE_DIR:${image}>/${image}.bin 0x08000000
      DEPENDS ${image} USES_TERMINAL COMMENT "Flashing ${image} with st-flash")
  else()
    add_custom_target(${name} COMMAND ${CMAKE_COMMAND} -E echo "install openocd or stlink-tools to flash" COMMAND false)
  endif()
endfunction()
if(DEFINED KIWI_BOARD_OPENOCD_CONFIG)
  kiwi_flash_target(flash-bringup ${image})
endif()

if(DEFINED KIWI_BOARD_QEMU_MACHINE)
  set(run_qemu ${PROJECT_SOURCE_DIR}/scripts/run-qemu ${KIWI_BOARD_QEMU_MACHINE})
  add_test(NAME ${image}.boot COMMAND ${run_qemu} $<TARGET_FILE:${image}>)
  set_tests_properties(${image}.boot PROPERTIES LABELS "target;qemu" TIMEOUT 120
                       PASS_REGULAR_EXPRESSION "selftest: passed")

  # The same image built to fail: proves a failing run fails the test.
  add_executable(${image}-forced-failure ${KIWI_BOARD_IMAGE_MAIN})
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
endif()

# The closed loop on the emulated boards: the full application with the plant
# simulated on the target, compared with the host's run of the same scenario
# (host_tests/boards/closed_loop_reference, from the host build in
# KIWI_HOST_TOOLS_DIR; scripts/test builds it first). Gains: the build's
# generated set (kiwi_control_gains, ethon-realistic at 20 kHz).
set(KIWI_SYSTEM_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with the standard library (test scripts)")
# Whole-tick instruction counts allowed (worst, mean), deterministic under
# -icount shift=0: the measured figures (docs/figures.md, "On target") + 10 %,
# so a regression fails ...closed-loop.instruction_ceiling, measured with every
# safety check on (the motor constants from the composition root). A change
# that costs instructions on purpose updates these and that table (scripts/figures).
set(KIWI_TICK_CEILING_float 2034 1958)  # measured: worst 1910, mean 1840 (+6.5 %, +6.4 %: never loosened)
set(KIWI_TICK_CEILING_fixed 19536 17402)  # measured: worst 17760, mean 15869 (+10 %, +9.7 %)
if(DEFINED KIWI_BOARD_QEMU_MACHINE AND DEFINED KIWI_BOARD_CLOSED_LOOP AND TARGET kiwi_firmware_app
   AND TARGET kiwi_control_gains)
  set(closed_loop ${image}-closed-loop)
  add_executable(${closed_loop} main_closed_loop.cpp)
  target_include_directories(${closed_loop} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${closed_loop} PRIVATE kiwi_board kiwi_firmware_app kiwi_firmware_text kiwi_control_gains kiwi_control_sim kiwi_eigen
                                               kiwi_warnings)
  target_compile_options(${closed_loop} PRIVATE ${KIWI_BOARD_APP_FLAGS})
  if(KIWI_BOARD_CLOSED_LOOP STREQUAL "fixed")
    target_compile_definitions(${closed_loop} PRIVATE KIWI_CLOSED_LOOP_FIXED)
  endif()
  kiwi_firmware_image(${closed_loop})
  # Its plant runs beside the application: the one image that may link kiwi_control_sim.
  set_target_properties(${closed_loop} PROPERTIES KIWI_SIMULATED_PLANT ON)

  set(reference ${KIWI_HOST_TOOLS_DIR}/host_tests/boards/closed_loop_reference)
  if(KIWI_BOARD_CLOSED_LOOP STREQUAL "fixed")
    set(comparison --exact)
  else()
    # Float: the target fuses multiply-adds (vfma), the host does not: 4-60x the
    # largest differences measured (docs/boards.md).
    set(comparison --tolerance speed=0.005,current=0.15,voltage=0.2,twist=0.0005)
  endif()
  set(log ${CMAKE_CURRENT_BINARY_DIR}/${closed_loop}.log)
  add_test(NAME ${closed_loop}.matches_host
           COMMAND ${KIWI_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/closed_loop/compare_trajectory.py
                   --target "${PROJECT_SOURCE_DIR}/scripts/run-qemu ${KIWI_BOARD_QEMU_MACHINE} $<TARGET_FILE:${closed_loop}>"
                   --reference "${reference} ${KIWI_BOARD_CLOSED_LOOP}" --target-log ${log} ${comparison})
  set_tests_properties(${closed_loop}.matches_host PROPERTIES LABELS "target;qemu" TIMEOUT 300
                       PASS_REGULAR_EXPRESSION "trajectories match" FAIL_REGULAR_EXPRESSION "DO NOT match"
                       FIXTURES_SETUP ${closed_loop}-run)
  # Reads the run's log (no second QEMU run).
  list(GET KIWI_TICK_CEILING_${KIWI_BOARD_CLOSED_LOOP} 0 worst_ceiling)
  list(GET KIWI_TICK_CEILING_${KIWI_BOARD_CLOSED_LOOP} 1 mean_ceiling)
  add_test(NAME ${closed_loop}.instruction_ceiling
           COMMAND ${KIWI_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/closed_loop/compare_trajectory.py
                   --check-log ${log} --worst-tick-ceiling ${worst_ceiling} --mean-tick-ceiling ${mean_ceiling})
  set_tests_properties(${closed_loop}.instruction_ceiling PROPERTIES LABELS "target;qemu"
                       FIXTURES_REQUIRED ${closed_loop}-run)
  # Proves the comparison fails on a departing trajectory: the same run (its
  # log) with one wheel speed moved by 0.1 rad/s must not match.
  add_test(NAME ${closed_loop}.departure_is_detected
           COMMAND ${KIWI_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/closed_loop/compare_trajectory.py
                   --target "/bin/cat ${log}" --perturb-target --reference "${reference} ${KIWI_BOARD_CLOSED_LOOP}"
                   ${comparison})
  set_tests_properties(${closed_loop}.departure_is_detected PROPERTIES LABELS "target;qemu"
                       FIXTURES_REQUIRED ${closed_loop}-run PASS_REGULAR_EXPRESSION "trajectories DO NOT match")

  if(KIWI_BOARD_CLOSED_LOOP STREQUAL "fixed")
    set(check ${KIWI_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tick_disassembly_check.py --objdump ${KIWI_ARM_OBJDUMP}
              --elf $<TARGET_FILE:${closed_loop}>)
    add_test(NAME ${closed_loop}.tick_has_no_floating_point
             COMMAND ${check} --root "kiwi::closed_loop::fixed_point_observe(" --root "kiwi::closed_loop::fixed_point_control(")
    # The same check on the plant simulator's float step must find floating point.
    add_test(NAME ${closed_loop}.float_code_is_detected
             COMMAND ${check} --root "kiwi::control::PlantSimulator<float>::advance(" --expect-float)
    set_tests_properties(${closed_loop}.tick_has_no_floating_point ${closed_loop}.float_code_is_detected
                         PROPERTIES LABELS "target")
  endif()
endif()

# The Nucleo-G474RE drive images (application + float MIMO controller): the
# drive image on the board's peripherals (20 kHz gains, tick from TIM1), and
# the HIL image (sensors and duties over CAN, lock-step with kiwi-plant at
# 1 kHz). `flash` flashes the drive image, flash-hil the HIL one,
# flash-bringup the peripheral bring-up image.
if(KIWI_BOARD STREQUAL "nucleo-g474re" AND TARGET kiwi_firmware_app AND TARGET kiwi_control_gains)
  foreach(variant drive hil)
    set(drive_image kiwidrive-nucleo-g474re-${variant})
    add_executable(${drive_image} nucleo-g474re/main_drive.cpp)
    # nucleo-g474re/configuration.hpp and the board's nucleo-g474re/board_config.hpp
    target_include_directories(${drive_image} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/boards)
    target_link_libraries(${drive_image} PRIVATE kiwi_board kiwi_board_hil kiwi_firmware_app kiwi_firmware_text kiwi_control_gains
                                                 kiwi_eigen kiwi_warnings)
    target_compile_options(${drive_image} PRIVATE ${KIWI_BOARD_APP_FLAGS})
    if(variant STREQUAL "hil")
      target_compile_definitions(${drive_image} PRIVATE KIWI_G474_HIL)
    endif()
    kiwi_firmware_image(${drive_image})
    kiwi_flash_target(flash-${variant} ${drive_image})
  endforeach()
  add_custom_target(flash)
  add_dependencies(flash flash-drive)

  # The drive image's tick runs from CCM SRAM (boards/nucleo-g474re/linker.ld):
  # the tick interrupt, run_tick and everything they call, and the board's
  # peripherals the tick reaches through the HAL (virtual calls: roots of their own).
  set(drive_elf $<TARGET_FILE:kiwidrive-nucleo-g474re-drive>)
  set(placement ${KIWI_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tick_placement_check.py --objdump ${KIWI_ARM_OBJDUMP}
                --elf ${drive_elf} --region 0x10000000:0x10008000)
  add_test(NAME kiwidrive-nucleo-g474re-drive.tick_in_ccm_sram
           COMMAND ${placement} --root TIM1_UP_TIM16_IRQHandler --root "(anonymous namespace)::run_tick("
                   --root "kiwi::firmware::DriveApplication<kiwi::control::DriveController<float> >::on_tick("
                   --root "kiwi::board::DriveStage::set_duties(" --root "kiwi::board::DriveStage::set_mode("
                   --root "kiwi::board::DriveStage::mode(" --root "kiwi::board::DriveStage::set_enable("
                   --root "kiwi::board::DriveStage::fault_asserted(" --root "kiwi::board::EncoderTimers::counts("
                   --root "kiwi::board::CurrentSense::latest(" --root "kiwi::board::IndependentWatchdog::kick("
                   --root "kiwi::board::CycleClock::cycle_count(")
  # The handler that runs the tick and then the CAN poll stays in flash: the
  # same check must find it outside.
  add_test(NAME kiwidrive-nucleo-g474re-drive.flash_code_is_detected
           COMMAND ${placement} --root "(anonymous namespace)::TickThenCan::on_tick(" --expect-outside)
  set_tests_properties(kiwidrive-nucleo-g474re-drive.tick_in_ccm_sram kiwidrive-nucleo-g474re-drive.flash_code_is_detected
                       PROPERTIES LABELS "target")
endif()
if(DEFINED KIWI_BOARD_OPENOCD_CONFIG AND NOT TARGET flash)
  add_custom_target(flash)
  add_dependencies(flash flash-bringup)
endif()
