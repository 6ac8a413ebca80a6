# The drive application: state machine, parameters and their flash store,
# and the application template over the controller (header-only with the
# safety monitor, instantiated by each board image and the tests).
add_library(kiwi_firmware_app STATIC
  src/gain_upload.cpp
  src/parameter_store.cpp
  src/parameters.cpp
  src/state_machine.cpp)
target_include_directories(kiwi_firmware_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(kiwi_firmware_app PUBLIC kiwi_protocol kiwi_hal kiwi_model_core kiwi_control_runtime PRIVATE kiwi_warnings)
