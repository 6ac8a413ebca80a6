# Board tests: register tables against the vendor SVDs, the SVD checker's own
# unit tests, and the Nucleo-G474RE configuration arithmetic and pin map.
set(KIWI_SVD_DIR ${PROJECT_SOURCE_DIR}/third_party/st-svd CACHE PATH "Directory holding STM32G474.svd and STM32F405.svd")
set(KIWI_SYSTEM_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with the standard library (svd_check.py)")

add_executable(board_register_table register_table_main.cpp)
target_include_directories(board_register_table PRIVATE ${PROJECT_SOURCE_DIR}/boards)
target_link_libraries(board_register_table PRIVATE kiwi_board_registers kiwi_warnings)

set(svd_check ${KIWI_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/svd_check.py)
foreach(pair "nucleo-g474re;STM32G474" "qemu-netduinoplus2;STM32F405")
  list(GET pair 0 board)
  list(GET pair 1 device)
  add_test(NAME boards.svd.${board}
           COMMAND ${svd_check} --svd ${KIWI_SVD_DIR}/${device}.svd
                   --table-command $<TARGET_FILE:board_register_table> ${board})
  set_tests_properties(boards.svd.${board} PROPERTIES LABELS "unit;boards"
                       PASS_REGULAR_EXPRESSION "entries checked against .*: 0 mismatches")
endforeach()

add_test(NAME boards.svd_checker COMMAND ${KIWI_SYSTEM_PYTHON} -m unittest -v test_svd_check
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(boards.svd_checker PROPERTIES LABELS "unit;boards" ENVIRONMENT "KIWI_SVD_DIR=${KIWI_SVD_DIR}"
                     FAIL_REGULAR_EXPRESSION "skipped|FAILED")

kiwi_add_test_program(board_tests
  SOURCES test_nucleo_g474re_config.cpp test_double_word_writer.cpp
  LIBRARIES kiwi_board_registers kiwi_firmware_app
  LABELS boards)
target_include_directories(board_tests PRIVATE ${PROJECT_SOURCE_DIR}/boards)

# The README's pin table is the constexpr pin map, printed.
add_test(NAME boards.readme_pin_map.nucleo-g474re
         COMMAND ${KIWI_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/readme_section_check.py
                 ${PROJECT_SOURCE_DIR}/boards/nucleo-g474re/README.md pin-map
                 $<TARGET_FILE:board_register_table> pin-map nucleo-g474re)
set_tests_properties(boards.readme_pin_map.nucleo-g474re PROPERTIES LABELS "unit;boards;docs")

# The emulated boards' closed-loop scenario on the host: the reference the
# target runs are compared with (firmware/images/emulated/images.cmake looks for it in
# KIWI_HOST_TOOLS_DIR, cmake/KiwiHostTools.cmake). Gains: the build's generated set.
if(TARGET kiwi_firmware_app AND TARGET kiwi_control_gains AND TARGET kiwi_model_params)
  add_executable(closed_loop_reference closed_loop_reference_main.cpp)
  target_include_directories(closed_loop_reference PRIVATE ${PROJECT_SOURCE_DIR}/firmware/images/emulated)
  target_link_libraries(closed_loop_reference PRIVATE kiwi_firmware_app kiwi_firmware_text kiwi_control_gains kiwi_control_sim kiwi_model_params
                                                      kiwi_eigen kiwi_warnings)
  # Round like the soft-float Cortex-M3: no fused multiply-adds, no SIMD
  # reordering. Optimised even in Debug: 48 000 ticks of unoptimised Eigen take minutes.
  target_compile_options(closed_loop_reference PRIVATE -ffp-contract=off -O2)
  target_compile_definitions(closed_loop_reference PRIVATE EIGEN_DONT_VECTORIZE
                             KIWI_ETHON_REALISTIC_CSV="${PROJECT_SOURCE_DIR}/model/params/ethon-realistic.csv")
  foreach(kind float fixed)
    add_test(NAME boards.closed_loop.host_${kind} COMMAND closed_loop_reference ${kind})
    set_tests_properties(boards.closed_loop.host_${kind} PROPERTIES LABELS "unit;boards"
                         PASS_REGULAR_EXPRESSION "closed-loop: passed")
  endforeach()
  add_test(NAME boards.closed_loop.parameters_are_ethon_realistic COMMAND closed_loop_reference check-parameters)
  set_tests_properties(boards.closed_loop.parameters_are_ethon_realistic PROPERTIES LABELS "unit;boards")
endif()
