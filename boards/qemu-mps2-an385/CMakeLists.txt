# Cortex-M3 (no FPU) as emulated by qemu-system-arm -M mps2-an385.
add_library(kiwi_board STATIC board.cpp vectors.cpp)
target_include_directories(kiwi_board PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(kiwi_board PUBLIC kiwi_hal kiwi_semihosting_board kiwi_cortex_m kiwi_board_registers PRIVATE kiwi_warnings)
target_link_options(kiwi_board INTERFACE -T${CMAKE_CURRENT_SOURCE_DIR}/linker.ld
                    -Wl,--undefined=kiwi_core_vectors -Wl,--undefined=kiwi_device_vectors
                    -Wl,--undefined=kiwi_board_exit)
set_property(TARGET kiwi_board APPEND PROPERTY INTERFACE_LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/linker.ld)
