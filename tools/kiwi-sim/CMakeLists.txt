add_executable(kiwi-sim main.cpp)
target_link_libraries(kiwi-sim PRIVATE kiwi_control_scenarios kiwi_model_params kiwi_warnings kiwi_tool_cli)
target_compile_definitions(kiwi-sim PRIVATE KIWI_SIM_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plot.py")
