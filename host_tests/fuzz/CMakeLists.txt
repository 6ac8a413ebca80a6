# Fuzz targets (docs/reliability.md). Each target fuzz_<name> has a committed
# seed corpus in corpus/<name>/.
#  - KIWI_FUZZ=ON (preset host-asan, clang): linked with libFuzzer, ASan and
#    UBSan; scripts/fuzz runs each for a bounded time (target kiwi_fuzzers),
#    starting from its corpus.
#  - Every other host build: linked with replay_main.cpp; the CTest test
#    fuzz.<name>.corpus replays the corpus, so it is a regression suite under
#    gcc too.
option(KIWI_FUZZ "Link the fuzz targets with libFuzzer (clang only)" OFF)
add_custom_target(kiwi_fuzzers)
# libFuzzer's coverage feedback on the code under test: the fuzz targets' own
# sources (with the header-only codec and application) and the compiled part
# of the firmware application. Only there: the same build runs the unit tests
# under ASan, and edge counters would slow the simulations for nothing.
if(KIWI_FUZZ AND TARGET kiwi_firmware_app)
  target_compile_options(kiwi_firmware_app PRIVATE -fsanitize=fuzzer-no-link)
endif()

function(kiwi_add_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBRARIES" ${ARGN})
  set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  if(NOT IS_DIRECTORY ${corpus})
    message(FATAL_ERROR "fuzz target ${name} has no seed corpus ${corpus}")
  endif()
  add_executable(fuzz_${name} ${ARG_SOURCES})
  target_link_libraries(fuzz_${name} PRIVATE kiwi_warnings ${ARG_LIBRARIES})
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(KIWI_FUZZ)
    target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer-no-link)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  else()
    target_sources(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/replay_main.cpp)
    add_test(NAME fuzz.${name}.corpus COMMAND fuzz_${name} ${corpus})
    set_tests_properties(fuzz.${name}.corpus PROPERTIES LABELS "unit;fuzz")
  endif()
  add_dependencies(kiwi_fuzzers fuzz_${name})
endfunction()

if(TARGET kiwi_protocol)
  kiwi_add_fuzz_target(can_codec SOURCES fuzz_can_codec.cpp LIBRARIES kiwi_protocol)
endif()
if(TARGET kiwi_firmware_app)
  kiwi_add_fuzz_target(parameter_store SOURCES fuzz_parameter_store.cpp LIBRARIES kiwi_firmware_app)
endif()
if(TARGET kiwi_model_params)
  # The parser's own source (kiwi_model_params' only file), linked into the
  # target itself like the other fuzz targets' code under test.
  kiwi_add_fuzz_target(parameter_file
    SOURCES fuzz_parameter_file.cpp ${PROJECT_SOURCE_DIR}/model/src/parameter_file.cpp
    LIBRARIES kiwi_model_core)
endif()
if(TARGET kiwi_firmware_app AND DEFINED KIWI_PROTOCOL_DBC)
  kiwi_add_fuzz_target(drive_application SOURCES fuzz_drive_application.cpp LIBRARIES kiwi_firmware_app kiwi_board_hil)
  target_include_directories(fuzz_drive_application PRIVATE ${PROJECT_SOURCE_DIR}/host_tests/firmware/fakes)
  target_compile_definitions(fuzz_drive_application PRIVATE KIWI_DBC_PATH="${KIWI_PROTOCOL_DBC}")
endif()
