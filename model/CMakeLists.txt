# The drivetrain model. The core (kinematics, dynamics, state space,
# discretisation, odometry) is header-only and templated on the scalar so the
# target can use it in float.
add_library(kiwi_model_core INTERFACE)
target_include_directories(kiwi_model_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(kiwi_model_core INTERFACE kiwi_eigen)

# Shipped parameter files, for tools and tests.
set(KIWI_MODEL_PARAMS_DIR ${CMAKE_CURRENT_SOURCE_DIR}/params CACHE INTERNAL "model/params")

# Host-only parts (exceptions, streams, heap): the parameter-file loader,
# which the design tools and host programs need, and the analysis
# (kiwi-model, its tests). Apart because the analysis is one of the slowest
# translation units to compile (Eigen's eigen/SVD solvers, real and complex):
# kiwi-fw, kiwi-plant and kiwi-gains (also built by every cross build) skip it.
if(NOT CMAKE_CROSSCOMPILING)
  add_library(kiwi_model_params STATIC src/parameter_file.cpp src/discrete_drivetrain.cpp)
  target_link_libraries(kiwi_model_params PUBLIC kiwi_model_core PRIVATE kiwi_warnings)
  if(NOT KIWI_GAINS_STANDALONE)
    add_library(kiwi_model STATIC src/analysis.cpp src/paper_checks.cpp)
    target_link_libraries(kiwi_model PUBLIC kiwi_model_params PRIVATE kiwi_warnings)
  endif()
endif()
