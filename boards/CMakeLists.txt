# Boards implement the HAL. Shared Cortex-M startup code lives in common/.
# Register descriptions (constexpr data) compile on the host too: the SVD
# checks in host_tests/boards print them.
add_library(kiwi_board_registers INTERFACE)
target_include_directories(kiwi_board_registers INTERFACE common/registers)
if(CMAKE_CROSSCOMPILING)
  add_library(kiwi_cortex_m STATIC common/cortex-m/startup.c common/cortex-m/vectors.cpp
                                   common/cortex-m/semihosting.cpp)
  target_include_directories(kiwi_cortex_m PUBLIC common/cortex-m)
  target_link_libraries(kiwi_cortex_m PUBLIC kiwi_board_registers PRIVATE kiwi_warnings)
  # The emulated boards' console and exit status (semihosting).
  add_library(kiwi_semihosting_board STATIC common/cortex-m/semihosting_board.cpp)
  target_link_libraries(kiwi_semihosting_board PUBLIC kiwi_cortex_m kiwi_hal PRIVATE kiwi_warnings)
endif()
add_subdirectory(${KIWI_BOARD})
add_subdirectory(hil)
