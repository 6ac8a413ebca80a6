# Host-side design (Riccati solver, LQR/Kalman, fixed-point formats, gain
# files); never on target.
add_library(kiwi_control_design STATIC src/design.cpp src/riccati.cpp src/fixed_design.cpp src/gain_file.cpp)
target_include_directories(kiwi_control_design PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(kiwi_control_design PUBLIC kiwi_control_runtime kiwi_model_params PRIVATE kiwi_warnings)
# The closed-loop tests and kiwi-sim run the design and the simulator for
# tens of thousands of ticks; unoptimised Eigen is ~500× slower, so the host
# design library is optimised in every configuration.
target_compile_options(kiwi_control_design PRIVATE $<$<CONFIG:Debug>:${KIWI_NUMERIC_OPT}>)
