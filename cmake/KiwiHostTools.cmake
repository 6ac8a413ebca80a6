# KIWI_HOST_TOOLS_DIR: the host build whose programs a cross build runs
# (tools/kiwi-gains/kiwi-gains, host_tests/boards/closed_loop_reference).
# A host build is its own host-tools build. A cross build defaults to the
# environment variable KIWI_HOST_TOOLS_DIR, else to the host preset's
# directory; point it at another host build with
#   cmake --preset qemu-netduinoplus2 -DKIWI_HOST_TOOLS_DIR=$PWD/build/host-release
if(CMAKE_CROSSCOMPILING)
  if(DEFINED ENV{KIWI_HOST_TOOLS_DIR})
    set(kiwi_host_tools_default $ENV{KIWI_HOST_TOOLS_DIR})
  else()
    set(kiwi_host_tools_default ${PROJECT_SOURCE_DIR}/build/host)
  endif()
else()
  set(kiwi_host_tools_default ${CMAKE_BINARY_DIR})
endif()
set(KIWI_HOST_TOOLS_DIR ${kiwi_host_tools_default} CACHE PATH
    "Host build whose kiwi-gains and closed_loop_reference a cross build runs (cmake/KiwiHostTools.cmake)")
