# Parameter identification from captured drive data: host only (exceptions,
# heap, files). The firmware never links it; its drive-side capture produces
# the record (capture.hpp) that this library reads.
add_library(kiwi_ident STATIC src/capture.cpp src/least_squares.cpp src/signals.cpp src/excitation.cpp
            src/fit.cpp src/model_simulator.cpp src/validation.cpp src/commissioning.cpp src/report.cpp)
target_include_directories(kiwi_ident PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# kiwi_protocol: the drive's parameter table, so commissioning names the drive's real parameters.
target_link_libraries(kiwi_ident PUBLIC kiwi_model_params PRIVATE kiwi_protocol kiwi_warnings)
# Regressions over ~10^5 rows and RK4 replays: fast even in a Debug build.
target_compile_options(kiwi_ident PRIVATE ${KIWI_NUMERIC_OPT})
