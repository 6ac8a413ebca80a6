# Nucleo-G474RE (STM32G474RE, Cortex-M4F at 170 MHz): its images, flashed
# through the on-board ST-LINK. No QEMU machine emulates the G474: the images
# are cross-built, size-, heap- and placement-checked.
#   kiwidrive-nucleo-g474re        peripheral bring-up (main_bringup.cpp), `flash-bringup`;
#   kiwidrive-nucleo-g474re-drive  the drive application on the board's peripherals
#                                  (20 kHz gains, tick from TIM1), `flash` / `flash-drive`;
#   kiwidrive-nucleo-g474re-hil    the same application with sensors and duties over
#                                  CAN, lock-step with kiwi-plant at 1 kHz, `flash-hil`.
# Their configuration: configuration.hpp, this board's composition root.
set(bringup kiwidrive-nucleo-g474re)
add_executable(${bringup} main_bringup.cpp)
target_include_directories(${bringup} PRIVATE ${PROJECT_SOURCE_DIR}/firmware/include)
target_link_libraries(${bringup} PRIVATE kiwi_board kiwi_model_core kiwi_warnings)
kiwi_firmware_image(${bringup})
kiwi_flash_target(flash-bringup ${bringup})
add_custom_target(flash)

if(NOT TARGET kiwi_firmware_app OR NOT TARGET kiwi_control_gains)
  add_dependencies(flash flash-bringup)
  return()
endif()
foreach(variant drive hil)
  set(drive_image kiwidrive-nucleo-g474re-${variant})
  add_executable(${drive_image} main_drive.cpp)
  # nucleo-g474re/configuration.hpp and the board's nucleo-g474re/board_config.hpp
  target_include_directories(${drive_image} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/.. ${PROJECT_SOURCE_DIR}/boards)
  target_link_libraries(${drive_image} PRIVATE kiwi_board kiwi_board_hil kiwi_firmware_app kiwi_firmware_text kiwi_control_gains
                                               kiwi_eigen kiwi_warnings)
  target_compile_options(${drive_image} PRIVATE ${KIWI_BOARD_APP_FLAGS})
  if(variant STREQUAL "hil")
    target_compile_definitions(${drive_image} PRIVATE KIWI_G474_HIL)
  endif()
  kiwi_firmware_image(${drive_image})
  kiwi_flash_target(flash-${variant} ${drive_image})
endforeach()
add_dependencies(flash flash-drive)

# The drive image's tick runs from CCM SRAM (boards/nucleo-g474re/linker.ld):
# the tick interrupt, run_tick and everything they call, and the board's
# peripherals the tick reaches through the HAL (virtual calls: roots of their own).
set(drive_elf $<TARGET_FILE:kiwidrive-nucleo-g474re-drive>)
set(placement ${KIWI_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/../tick_placement_check.py --objdump ${KIWI_ARM_OBJDUMP}
              --elf ${drive_elf} --region 0x10000000:0x10008000)
add_test(NAME kiwidrive-nucleo-g474re-drive.tick_in_ccm_sram
         COMMAND ${placement} --root TIM1_UP_TIM16_IRQHandler --root "(anonymous namespace)::run_tick("
                 --root "kiwi::firmware::DriveApplication<kiwi::control::DriveController<float>, kiwi::hal::Board>::on_tick("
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
