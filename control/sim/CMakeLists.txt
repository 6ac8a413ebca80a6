# The simulated drivetrain: the plant simulator and the H-bridges in front of
# it. Header-only, fixed-size, no heap: the emulated closed loop runs it on
# the target too (the only firmware image allowed to, see KiwiArchitecture.cmake).
add_library(kiwi_control_sim INTERFACE)
target_include_directories(kiwi_control_sim INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(kiwi_control_sim INTERFACE kiwi_model_core)

# The closed-loop scenarios of kiwi-sim and the tests (host only): apart from
# the design, so kiwi-fw and kiwi-gains (every build's first programs) do not
# wait for them.
if(NOT CMAKE_CROSSCOMPILING AND NOT KIWI_GAINS_STANDALONE)
  add_library(kiwi_control_scenarios STATIC src/scenario.cpp)
  target_link_libraries(kiwi_control_scenarios PUBLIC kiwi_control_sim kiwi_control_design PRIVATE kiwi_warnings)
  target_compile_options(kiwi_control_scenarios PRIVATE $<$<CONFIG:Debug>:${KIWI_NUMERIC_OPT}>)
endif()
