kiwi_add_test_program(model_tests
  SOURCES test_kinematics.cpp test_drivetrain.cpp test_discretization.cpp test_parameter_file.cpp test_odometry.cpp test_analysis.cpp
  LIBRARIES kiwi_model
  LABELS model)
target_compile_definitions(model_tests PRIVATE KIWI_MODEL_PARAMS_DIR="${KIWI_MODEL_PARAMS_DIR}")

# The command-line contract of kiwi-model (JSON keys, plots, exit statuses).
add_test(NAME model_cli COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:kiwi-model>
         ${KIWI_MODEL_PARAMS_DIR} ${CMAKE_CURRENT_BINARY_DIR}/cli)
set_tests_properties(model_cli PROPERTIES LABELS "unit;model")

# docs/figures.md's "paper" section is kiwi-model paper's output.
add_test(NAME model_figures_paper COMMAND ${KIWI_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/figures --check
                                          --host-build ${CMAKE_BINARY_DIR} paper)
set_tests_properties(model_figures_paper PROPERTIES LABELS "unit;model;docs")

# Cross-check against GNU Octave's control package (independent model build,
# c2d, isctrb/isobsv, eig, expm, bode). The last test feeds the two sides
# different parameter files and must fail: the checker can see a difference.
find_program(OCTAVE_CLI octave-cli)
if(OCTAVE_CLI)
  foreach(set ethon-paper ethon-realistic robotino)
    add_test(NAME model_octave_crosscheck.${set}
             COMMAND ${OCTAVE_CLI} --no-gui --no-init-file --quiet ${CMAKE_CURRENT_SOURCE_DIR}/octave_crosscheck.m
                     $<TARGET_FILE:kiwi-model> ${KIWI_MODEL_PARAMS_DIR}/${set}.csv)
    set_tests_properties(model_octave_crosscheck.${set} PROPERTIES LABELS "unit;model;octave" TIMEOUT 60)
  endforeach()
  add_test(NAME model_octave_crosscheck.detects_mismatch
           COMMAND ${OCTAVE_CLI} --no-gui --no-init-file --quiet ${CMAKE_CURRENT_SOURCE_DIR}/octave_crosscheck.m
                   $<TARGET_FILE:kiwi-model> ${KIWI_MODEL_PARAMS_DIR}/ethon-paper.csv
                   ${KIWI_MODEL_PARAMS_DIR}/ethon-realistic.csv)
  set_tests_properties(model_octave_crosscheck.detects_mismatch PROPERTIES LABELS "unit;model;octave" WILL_FAIL TRUE
                       TIMEOUT 60)
else()
  message(WARNING "octave-cli not found: the Octave cross-check of the model is not run")
endif()
