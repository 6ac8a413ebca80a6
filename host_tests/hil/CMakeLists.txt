# Hardware-in-the-loop tests on a real SocketCAN bus. Each test program runs
# under scripts/with-vcan: directly where the kernel has vcan, otherwise in one
# user-mode-linux boot per CTest test (about 2-4 s each), so checks that
# share a setup are grouped into one program or script.
set(KIWI_WITH_VCAN ${PROJECT_SOURCE_DIR}/scripts/with-vcan)

add_executable(hil_socket_can_tests ${PROJECT_SOURCE_DIR}/host_tests/runner_main.cpp test_socket_can.cpp)
target_link_libraries(hil_socket_can_tests PRIVATE PkgConfig::CPPUTEST kiwi_warnings kiwi_board)
add_test(NAME hil.socket_can COMMAND ${KIWI_WITH_VCAN} $<TARGET_FILE:hil_socket_can_tests> -v)
set_tests_properties(hil.socket_can PROPERTIES LABELS "hil" TIMEOUT 120
                     FAIL_REGULAR_EXPRESSION "Errors \\(;0 tests ran")

# can-utils against the same bus: the tools the other tests use work here.
add_test(NAME hil.can_utils_smoke COMMAND ${KIWI_WITH_VCAN} ${CMAKE_CURRENT_SOURCE_DIR}/can_utils_smoke.sh)
set_tests_properties(hil.can_utils_smoke PROPERTIES LABELS "hil" TIMEOUT 120)

# The host board's pieces that need no bus: ordinary unit tests.
kiwi_add_test_program(host_board_tests SOURCES test_host_board.cpp LIBRARIES kiwi_board kiwi_board_hil LABELS boards)

# The lock-step link on its own: plant end against a minimal answering drive,
# 5000 exchanges, none lost, repeated or out of order (exit status).
add_test(NAME hil.lockstep_link COMMAND ${KIWI_WITH_VCAN} $<TARGET_FILE:kiwi-hil-link-bench> --exchanges 5000)
set_tests_properties(hil.lockstep_link PROPERTIES LABELS "hil" TIMEOUT 120)

# kiwi-plant's drivetrain simulation (needs the control library's plant
# simulator): plain unit tests.
if(TARGET kiwi_plant_model)
  kiwi_add_test_program(plant_model_tests SOURCES test_drivetrain_plant.cpp LIBRARIES kiwi_plant_model LABELS hil_unit)
endif()

# The HIL scenarios: kiwi-fw + kiwi-plant + kiwi-ctl / a python-can client.
if(TARGET kiwi-fw AND TARGET kiwi-plant)
  set(hil_scenario_script ${CMAKE_CURRENT_SOURCE_DIR}/hil_scenarios.sh)
  foreach(scenario twist-timeout flood docs-client lockstep-60s lockstep-load)
    add_test(NAME hil.${scenario}
             COMMAND ${KIWI_WITH_VCAN} ${hil_scenario_script} ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${scenario})
    set_tests_properties(hil.${scenario} PROPERTIES LABELS "hil" TIMEOUT 900 FAIL_REGULAR_EXPRESSION "FAIL:")
  endforeach()
endif()

# Fault scenarios: the bus or the plant goes away mid-motion.
if(TARGET kiwi-fw AND TARGET kiwi-plant)
  add_test(NAME hil.fault-cable-pulled
           COMMAND ${KIWI_WITH_VCAN} ${CMAKE_CURRENT_SOURCE_DIR}/fault_scenarios.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} cable-pulled)
  set_tests_properties(hil.fault-cable-pulled PROPERTIES LABELS "hil" TIMEOUT 900 FAIL_REGULAR_EXPRESSION "FAIL:")
endif()

# The kiwidrive Python library and CLI against kiwi-fw + kiwi-plant (two drives
# on one bus), in two groups of test classes so each stays well inside its limit.
if(TARGET kiwi-fw AND TARGET kiwi-plant AND EXISTS /usr/bin/python3)
  set(kiwidrive_hil_groups
      "library:T1EnableTwistTelemetry T3TwoDrives"
      "params:T2Parameters"
      "errors-cli:T4Errors T5CliDrive")
  foreach(group IN LISTS kiwidrive_hil_groups)
    string(REPLACE ":" ";" group_parts "${group}")
    list(GET group_parts 0 group_name)
    list(GET group_parts 1 group_classes)
    separate_arguments(group_classes)
    add_test(NAME hil.kiwidrive-${group_name}
             COMMAND ${KIWI_WITH_VCAN} /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/kiwidrive_hil.py
                     ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${group_classes})
    set_tests_properties(hil.kiwidrive-${group_name} PROPERTIES LABELS "hil;python" TIMEOUT 300
                         ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
  endforeach()
endif()

# The identification over CAN, each a Python script under with-vcan against
# kiwi-fw and kiwi-plant (BUILD_DIR SOURCE_DIR), with its timeout in s and
# any further test properties (PROPERTY VALUE ...).
function(kiwi_add_ident_hil_test name script timeout)
  add_test(NAME ${name}
           COMMAND ${KIWI_WITH_VCAN} /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/${script}
                   ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES LABELS "hil;python;ident" TIMEOUT ${timeout}
                       ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1" ${ARGN})
endfunction()

if(TARGET kiwi-fw AND TARGET kiwi-plant AND TARGET kiwi-ident AND EXISTS /usr/bin/python3)
  # Commissioning: the drive runs the pulses and records, the kiwidrive
  # library downloads the capture, kiwi-ident commission finds the plant's
  # reversed motor; motor_3_polarity = -1 corrects it. Then a reversed
  # encoder, two swapped motors, a dead encoder and an open lead, each alone.
  kiwi_add_ident_hil_test(hil.ident-commissioning ident_hil.py 600)
  # The whole procedure, as a user runs it: `kiwidrive identify` against
  # kiwi-plant running a perturbed set kiwi-ident never sees (values within the
  # stated tolerances, held-out fit, the file written), and against a miswired
  # plant (stops after commissioning with the fix named, nothing written).
  kiwi_add_ident_hil_test(hil.identify identify_hil.py 900)
  # The electrical identification alone at the PWM rate: kiwi-fw and
  # kiwi-plant at 20 kHz, `kiwidrive identify --electrical-only
  # --skip-commissioning` on the same hidden perturbed set, R, L and k_e of
  # every motor within 2 %, the rest the base file's and labelled so. Once it
  # passed, its file is kept as hil-ident/electrical.csv in the build tree.
  kiwi_add_ident_hil_test(hil.identify-electrical identify_electrical_hil.py 600
                          FIXTURES_SETUP hil-ident-electrical)
  # The mechanics at 1 kHz with that file, the user's second step: `kiwidrive
  # identify --electrical-from hil-ident/electrical.csv --skip-commissioning`
  # on the same hidden set, no electrical run, R, L and k_e exactly the file's,
  # the mechanics within hil.identify's tolerances, the held-out fit >= 90 %.
  kiwi_add_ident_hil_test(hil.identify-from-electrical identify_from_electrical_hil.py 600
                          FIXTURES_REQUIRED hil-ident-electrical)
endif()

# Retuning over CAN: kiwi-gains designs from a perturbed file, `kiwidrive gains
# upload --select` stores the set in kiwi-fw's parameter store, the next enable
# runs it (GainSetInUse), corrupted and wrong-rate uploads are refused.
if(TARGET kiwi-fw AND TARGET kiwi-gains AND EXISTS /usr/bin/python3)
  add_test(NAME hil.gains-upload
           COMMAND ${KIWI_WITH_VCAN} /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/gains_hil.py
                   ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(hil.gains-upload PROPERTIES LABELS "hil;python" TIMEOUT 300
                       ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()

# The web console (`kiwidrive ui`) in Debian's headless Chromium against kiwi-fw +
# kiwi-plant inside user-mode-linux, reached over the slcan bridge of with-vcan --slcan.
if(TARGET kiwi-fw AND TARGET kiwi-plant AND EXISTS /usr/bin/python3 AND EXISTS /usr/bin/chromium)
  add_test(NAME hil.kiwidrive-console
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/kiwidrive_console_test.py
                   ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}/kiwidrive-console.png)
  set_tests_properties(hil.kiwidrive-console PROPERTIES LABELS "hil;python;browser" TIMEOUT 300
                       FAIL_REGULAR_EXPRESSION "FAIL:" ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()
