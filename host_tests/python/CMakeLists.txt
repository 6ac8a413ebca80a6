# The kiwidrive host library (tools/kiwidrive) on Debian's Python 3 and
# python3-can: unit tests against a simulated drive on python-can's virtual
# bus, one CTest test per test class, and the generated-table check.
set(KIWI_SYSTEM_PYTHON /usr/bin/python3)
if(EXISTS ${KIWI_SYSTEM_PYTHON})
  add_test(NAME kiwidrive.protocol_table_in_sync
           COMMAND ${KIWI_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/firmware/protocol/generate_python.py --check)
  set_tests_properties(kiwidrive.protocol_table_in_sync PROPERTIES LABELS "unit;protocol;python")

  foreach(group Codec StateMachine Telemetry Parameters Capture GainFile Errors TwoDrives Cli Identify Console GeneratedTable)
    add_test(NAME kiwidrive.unit.${group}
             COMMAND ${KIWI_SYSTEM_PYTHON} -m unittest -v test_kiwidrive.${group}
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
    set_tests_properties(kiwidrive.unit.${group} PROPERTIES LABELS "unit;python" TIMEOUT 120
                         ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
  endforeach()

  # gains.py's layout signature against the firmware's, as a firmware program prints it.
  add_test(NAME kiwidrive.unit.GainLayout
           COMMAND ${KIWI_SYSTEM_PYTHON} -m unittest -v test_kiwidrive.GainLayout
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(kiwidrive.unit.GainLayout PROPERTIES LABELS "unit;python" TIMEOUT 120
                       ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;KIWI_GAIN_LAYOUT_VECTOR=$<TARGET_FILE:gain_layout_vector>")
endif()
