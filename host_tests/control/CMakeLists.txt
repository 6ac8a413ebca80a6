kiwi_add_test_program(control_tests
  SOURCES test_saturation.cpp test_riccati.cpp test_plant_simulator.cpp test_reference_shaper.cpp
          test_closed_loop.cpp test_fixed_point.cpp test_gain_file.cpp test_tick_split.cpp
          test_tick_cost.cpp test_current_offset.cpp test_h_bridge.cpp test_controller_contract.cpp
  LIBRARIES kiwi_control_scenarios kiwi_model
  LABELS control)
target_compile_definitions(control_tests PRIVATE KIWI_PARAMS_DIR="${KIWI_MODEL_PARAMS_DIR}")
# The firmware tests' fake controller, checked against the controller contract.
target_include_directories(control_tests PRIVATE ${PROJECT_SOURCE_DIR}/host_tests/firmware/fakes)

# The compiled-in gain headers must compile and unpack (float and fixed point).
kiwi_add_test_program(control_gain_set_tests
  SOURCES test_compiled_gains.cpp
  LIBRARIES kiwi_control_gains kiwi_control_scenarios kiwi_model
  LABELS control)
target_compile_definitions(control_gain_set_tests PRIVATE KIWI_PARAMS_DIR="${KIWI_MODEL_PARAMS_DIR}")

# Cross-check of the Riccati solutions against Octave's control package
# (dlqr/dlqe, SLICOT underneath); fails when the gains differ by more than 1e-6.
find_program(OCTAVE_CLI octave-cli)
if(OCTAVE_CLI)
  add_test(NAME control.riccati_vs_octave
    COMMAND sh -c "$<TARGET_FILE:kiwi-gains> --params ${KIWI_MODEL_PARAMS_DIR}/ethon-realistic.csv --rate 20000 --octave-check riccati_check.m && ${OCTAVE_CLI} --no-gui --quiet riccati_check.m"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(control.riccati_vs_octave PROPERTIES LABELS "unit;control;octave" TIMEOUT 120)
endif()
# Optimised like kiwi_control_design: the closed-loop groups simulate ~10⁵ ticks.
target_compile_options(control_tests PRIVATE $<$<CONFIG:Debug>:-O1>)
