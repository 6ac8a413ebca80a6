# What runs on the board: the controllers, their fixed-point form and its
# float adapter, reference shaping, saturation, current-offset learning and
# the gain structures. Header-only, fixed-size, no heap.
add_library(kiwi_control_runtime INTERFACE)
target_include_directories(kiwi_control_runtime INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(kiwi_control_runtime INTERFACE kiwi_model_core)
