# kiwi-ctl: enable/disable, twists and scripted motions, live telemetry, CSV
# recording and PNG plots (plot_run.py, Debian's gnuplot-nox).
add_executable(kiwi-ctl main.cpp)
target_compile_definitions(kiwi-ctl PRIVATE KIWI_CTL_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plot_run.py")
find_package(CLI11 CONFIG REQUIRED)  # Debian libcli11-dev
target_link_libraries(kiwi-ctl PRIVATE kiwi_board kiwi_protocol kiwi_model_core kiwi_warnings CLI11::CLI11)
# The command-line convention shared with kiwi-gains.
target_include_directories(kiwi-ctl PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../kiwi-gains)
