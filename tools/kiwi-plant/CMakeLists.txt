# kiwi-plant: the drivetrain simulator as its own process for HIL, and the
# plant end of the lock-step exchange (plant_link), which kiwi-hil-link-bench
# measures on its own.
add_library(kiwi_plant_link STATIC plant_link.cpp)
target_include_directories(kiwi_plant_link PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(kiwi_plant_link PUBLIC kiwi_board kiwi_board_hil kiwi_protocol PRIVATE kiwi_warnings)

add_executable(kiwi-hil-link-bench link_bench.cpp)
target_link_libraries(kiwi-hil-link-bench PRIVATE kiwi_plant_link kiwi_warnings kiwi_tool_cli)

# The simulated drivetrain is the control library's PlantSimulator.
if(NOT EXISTS ${PROJECT_SOURCE_DIR}/control/sim/include/kiwi/control/plant_simulator.hpp)
  message(STATUS "kiwi-plant: control/sim/include/kiwi/control/plant_simulator.hpp missing, kiwi-plant not built")
  return()
endif()
add_library(kiwi_plant_model STATIC drivetrain_plant.cpp misbehaviour.cpp)
target_link_libraries(kiwi_plant_model PUBLIC kiwi_plant_link kiwi_control_sim kiwi_model_core PRIVATE kiwi_ident kiwi_warnings)

add_executable(kiwi-plant main.cpp)
target_link_libraries(kiwi-plant PRIVATE kiwi_plant_model kiwi_model_params kiwi_warnings kiwi_tool_cli)

# The plant integrates ~50 RK4 sub-steps per millisecond: it has to keep up
# with real time (and the HIL tests) even in a Debug build.
target_compile_options(kiwi_plant_model PRIVATE -O2)
target_compile_options(kiwi-plant PRIVATE -O2)
