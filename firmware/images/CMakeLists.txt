# The images of the board being built. Each board's images (their mains, the
# image list and the board's composition root) live in one folder named after
# the board; the two emulated boards share theirs in emulated/.
include(${PROJECT_SOURCE_DIR}/cmake/KiwiFirmwareImage.cmake)
set(KIWI_SYSTEM_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with the standard library (test scripts)")

# Flashing a real board: OpenOCD through the on-board ST-LINK (st-flash as fallback).
function(kiwi_flash_target name image)
  find_program(KIWI_OPENOCD openocd)
  find_program(KIWI_ST_FLASH st-flash)
  if(KIWI_OPENOCD)
    add_custom_target(${name}
      COMMAND ${KIWI_OPENOCD} ${KIWI_BOARD_OPENOCD_CONFIG} -c "program $<TARGET_FILE:${image}> verify reset exit"
      DEPENDS ${image} USES_TERMINAL COMMENT "Flashing ${image} with OpenOCD")
  elseif(KIWI_ST_FLASH)
    add_custom_target(${name}
      COMMAND ${KIWI_ST_FLASH} --reset write $<TARGET_FILE_DIR:${image}>/${image}.bin 0x08000000
      DEPENDS ${image} USES_TERMINAL COMMENT "Flashing ${image} with st-flash")
  else()
    add_custom_target(${name} COMMAND ${CMAKE_COMMAND} -E echo "install openocd or stlink-tools to flash" COMMAND false)
  endif()
endfunction()

if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${KIWI_BOARD}/CMakeLists.txt)
  message(FATAL_ERROR "board ${KIWI_BOARD} has no images: add firmware/images/${KIWI_BOARD}/CMakeLists.txt")
endif()
add_subdirectory(${KIWI_BOARD})
