kiwi_add_test_program(ident_tests
  SOURCES test_capture.cpp test_least_squares.cpp test_excitation.cpp test_accuracy.cpp test_commissioning.cpp
          test_refusal.cpp test_misbehaviour.cpp
  LIBRARIES kiwi_ident_procedure
  LABELS ident)
target_compile_definitions(ident_tests PRIVATE KIWI_MODEL_PARAMS_DIR="${KIWI_MODEL_PARAMS_DIR}")

# The command-line contract of kiwi-ident: simulate, fit, validate with plots,
# and the exit statuses of a refused fit and of wrong wiring.
add_test(NAME ident_cli COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:kiwi-ident>
         ${KIWI_MODEL_PARAMS_DIR} ${CMAKE_CURRENT_BINARY_DIR}/cli)
set_tests_properties(ident_cli PROPERTIES LABELS "unit;ident" TIMEOUT 120)

# Closing the loop: gains from the identified file, run by kiwi-sim on the
# hidden plant, keep the twist direction within 1 degree; the nominal file's do worse.
add_test(NAME ident_closed_loop
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/closed_loop_test.sh $<TARGET_FILE:kiwi-ident>
                 $<TARGET_FILE:kiwi-gains> $<TARGET_FILE:kiwi-sim> ${KIWI_MODEL_PARAMS_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/closed_loop)
set_tests_properties(ident_closed_loop PROPERTIES LABELS "unit;ident" TIMEOUT 240)
