# kiwi-fw: the drive application as a Linux process on SocketCAN, with the
# plant in-process (sim) or on the bus (hil, lock-step with kiwi-plant).
# Needs the gain design (kiwi_control_design) and the plant (tools/kiwi-plant).
if(NOT TARGET kiwi_control_design OR NOT EXISTS ${PROJECT_SOURCE_DIR}/control/sim/include/kiwi/control/plant_simulator.hpp)
  message(STATUS "kiwi-fw: the control library's design or plant simulator is missing, kiwi-fw not built")
  return()
endif()
add_executable(kiwi-fw main.cpp)
# host/configuration.hpp: the host board's composition root, with the images.
target_include_directories(kiwi-fw PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/firmware/images)
target_link_libraries(kiwi-fw PRIVATE kiwi_firmware_app kiwi_control_design kiwi_plant_model kiwi_board kiwi_board_hil kiwi_model_params
                                      kiwi_warnings kiwi_tool_cli)
# Real-time tick plus the in-process plant: optimised even in a Debug build.
target_compile_options(kiwi-fw PRIVATE -O2)
