# Firmware application tests: one CppUTest program, one TEST_GROUP per module,
# fakes for every HAL interface in fakes/.
kiwi_add_test_program(firmware_tests
  SOURCES test_codec.cpp test_state_machine.cpp test_parameters.cpp test_safety_monitor.cpp
          test_motion_limits.cpp test_odometry.cpp test_drive_application.cpp test_drive_tick.cpp
          test_motion_command.cpp test_stop_supervisor.cpp test_frame_dispatcher.cpp test_telemetry_scheduler.cpp
          test_parameter_server.cpp test_hil_board.cpp test_protocol_tables.cpp test_spsc_slot.cpp
          test_capture_recorder.cpp test_capture_download.cpp test_gain_upload.cpp test_hil_link.cpp
          test_store_job.cpp test_twist_estimate.cpp
  LIBRARIES kiwi_firmware_app kiwi_board_hil
  LABELS firmware)
target_include_directories(firmware_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/fakes)

# Every board's composition root (firmware/images/<board>/configuration.hpp).
kiwi_add_test_program(firmware_composition_root_tests
  SOURCES test_composition_roots.cpp
  LIBRARIES kiwi_firmware_app
  LABELS firmware)
target_include_directories(firmware_composition_root_tests PRIVATE ${PROJECT_SOURCE_DIR}/firmware/images ${PROJECT_SOURCE_DIR}/boards)

# The application with the real controllers on the simulated drivetrain.
if(TARGET kiwi_control_design)
  kiwi_add_test_program(firmware_closed_loop_tests
    SOURCES test_closed_loop.cpp test_fault_injection.cpp test_channel_wiring.cpp test_excitation_run.cpp
    LIBRARIES kiwi_firmware_app kiwi_board_hil kiwi_control_design kiwi_control_sim
    LABELS firmware)
  target_include_directories(firmware_closed_loop_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/fakes)
  target_compile_definitions(firmware_closed_loop_tests PRIVATE KIWI_PARAMS_DIR="${KIWI_MODEL_PARAMS_DIR}")
  # The plant simulation and the controllers are header-only Eigen code: -O0
  # makes this program 10x slower for no debugging benefit.
  set_source_files_properties(test_closed_loop.cpp test_fault_injection.cpp test_channel_wiring.cpp test_excitation_run.cpp PROPERTIES COMPILE_OPTIONS "${KIWI_NUMERIC_OPT}")

  # A simulated hour of driving: prints the estimate errors and the
  # memory at the start and the end, fails on drift or growth (3.6 million
  # ticks of plant, firmware and controller).
  add_executable(firmware_endurance endurance_main.cpp)
  target_link_libraries(firmware_endurance PRIVATE kiwi_firmware_app kiwi_board_hil kiwi_control_design kiwi_control_sim kiwi_warnings
                                                   PkgConfig::CPPUTEST)
  target_include_directories(firmware_endurance PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/fakes)
  target_compile_definitions(firmware_endurance PRIVATE KIWI_PARAMS_DIR="${KIWI_MODEL_PARAMS_DIR}")
  # -O3 without Eigen's index asserts and without gcov counters: the plant's
  # ~51 RK4 sub-steps per tick dominate, and this brings the hour from about
  # 190 s to 40 s of CPU. (Eigen code shared with the design library then
  # differs only in its asserts; the closed-loop tests keep them.)
  set_source_files_properties(endurance_main.cpp PROPERTIES COMPILE_OPTIONS
                              "-O3;-DEIGEN_NO_DEBUG;-fno-profile-arcs;-fno-test-coverage")
  add_test(NAME firmware.endurance_1h COMMAND firmware_endurance --seconds 3600)
  set_tests_properties(firmware.endurance_1h PROPERTIES LABELS "firmware;endurance" TIMEOUT 300)
  # The same checks over two simulated minutes: what the host-asan run
  # (scripts/asan) takes instead of the hour. Its work is fixed (120 000
  # ticks, about 75 s of CPU under ASan); the timeout only catches a hang, so
  # it leaves room for a machine that shares its two cores with three lanes.
  add_test(NAME firmware.endurance_2min COMMAND firmware_endurance --seconds 120)
  set_tests_properties(firmware.endurance_2min PROPERTIES LABELS "firmware" TIMEOUT 900)

  # Figures, not a test: what a tick costs on this host (build it in host-release).
  add_executable(firmware_tick_benchmark tick_benchmark.cpp)
  target_link_libraries(firmware_tick_benchmark PRIVATE kiwi_firmware_app kiwi_board_hil kiwi_control_design kiwi_control_sim kiwi_warnings)
  target_include_directories(firmware_tick_benchmark PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/fakes)
  target_compile_definitions(firmware_tick_benchmark PRIVATE KIWI_PARAMS_DIR="${KIWI_MODEL_PARAMS_DIR}")
endif()

# The gain layout kiwidrive checks its signature against (host_tests/python).
add_executable(gain_layout_vector gain_layout_vector.cpp)
target_link_libraries(gain_layout_vector PRIVATE kiwi_firmware_app kiwi_warnings)

# DBC cross-check: the firmware codec against an independent decoder (candied).
add_executable(protocol_vectors protocol_vectors.cpp)
target_link_libraries(protocol_vectors PRIVATE kiwi_protocol kiwi_warnings)
find_program(KIWI_NODE node)
if(KIWI_NODE)
  add_test(NAME protocol.dbc_cross_check
           COMMAND ${KIWI_NODE} ${PROJECT_SOURCE_DIR}/tools/dbc-check/check-codec.cjs
                   --dbc ${PROJECT_SOURCE_DIR}/firmware/protocol/kiwidrive.dbc --codec $<TARGET_FILE:protocol_vectors>)
  set_tests_properties(protocol.dbc_cross_check PROPERTIES LABELS "unit;firmware;protocol"
                       FAIL_REGULAR_EXPRESSION "dbc-check: the")

  # The cross-check must fail on a drift: run it on copies of the DBC with one
  # signal's factor changed and one signal moved by a bit; they pass only when
  # the check reports the disagreement (so a missing candied cannot pass them).
  file(READ ${PROJECT_SOURCE_DIR}/firmware/protocol/kiwidrive.dbc kiwi_dbc_text)
  string(REPLACE " SG_ omega_rad_s : 32|16@1- (0.001,0)" " SG_ omega_rad_s : 32|16@1- (0.002,0)"
         kiwi_dbc_factor "${kiwi_dbc_text}")
  string(REPLACE " SG_ bus_voltage_v : 48|8@1+ (0.25,0)" " SG_ bus_voltage_v : 47|8@1+ (0.25,0)"
         kiwi_dbc_moved "${kiwi_dbc_text}")
  foreach(drift factor moved)
    if("${kiwi_dbc_${drift}}" STREQUAL "${kiwi_dbc_text}")
      message(FATAL_ERROR "host_tests/firmware: the '${drift}' drift no longer applies to kiwidrive.dbc; update it")
    endif()
    file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/kiwidrive-drift-${drift}.dbc "${kiwi_dbc_${drift}}")
    add_test(NAME protocol.dbc_cross_check_detects_${drift}_drift
             COMMAND ${KIWI_NODE} ${PROJECT_SOURCE_DIR}/tools/dbc-check/check-codec.cjs
                     --dbc ${CMAKE_CURRENT_BINARY_DIR}/kiwidrive-drift-${drift}.dbc
                     --codec $<TARGET_FILE:protocol_vectors>)
    set_tests_properties(protocol.dbc_cross_check_detects_${drift}_drift PROPERTIES
                         LABELS "unit;firmware;protocol" PASS_REGULAR_EXPRESSION "disagree")
  endforeach()
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/firmware/protocol/kiwidrive.dbc)
else()
  message(WARNING "node not found: the DBC cross-check test (protocol.dbc_cross_check) is not registered")
endif()
