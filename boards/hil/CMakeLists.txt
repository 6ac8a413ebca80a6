# The HIL board (header-only): the drive's sensors, bridges and tick over a
# CAN bus to a plant. Used on the host (kiwi-fw --plant hil) and in the
# Nucleo-G474RE HIL image.
add_library(kiwi_board_hil INTERFACE)
target_include_directories(kiwi_board_hil INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(kiwi_board_hil INTERFACE kiwi_hal kiwi_protocol)
