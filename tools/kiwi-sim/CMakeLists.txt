add_executable(kiwi-sim main.cpp)
find_package(CLI11 CONFIG REQUIRED)  # Debian libcli11-dev
target_link_libraries(kiwi-sim PRIVATE kiwi_control_scenarios kiwi_model_params kiwi_warnings CLI11::CLI11)
target_compile_definitions(kiwi-sim PRIVATE KIWI_SIM_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plot.py")
# The command-line convention shared with kiwi-gains.
target_include_directories(kiwi-sim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../kiwi-gains)
