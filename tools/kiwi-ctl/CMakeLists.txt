# kiwi-ctl: enable/disable, twists and scripted motions, live telemetry, CSV
# recording and PNG plots (plot_run.py, Debian's gnuplot-nox).
add_executable(kiwi-ctl main.cpp)
target_compile_definitions(kiwi-ctl PRIVATE KIWI_CTL_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plot_run.py")
target_link_libraries(kiwi-ctl PRIVATE kiwi_board kiwi_protocol kiwi_model_core kiwi_warnings kiwi_tool_cli)
