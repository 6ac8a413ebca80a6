# kiwi-gains designs gain sets on the host. It also builds as a project of its
# own, so a cross build can make the host tool it needs (control/CMakeLists.txt).
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.25)
  project(kiwi-gains LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  get_filename_component(KIWI_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
  set(PROJECT_SOURCE_DIR ${KIWI_ROOT})
  include(${KIWI_ROOT}/cmake/KiwiWarnings.cmake)
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
  add_library(kiwi_eigen INTERFACE)
  target_link_libraries(kiwi_eigen INTERFACE Eigen3::Eigen)
  target_compile_definitions(kiwi_eigen INTERFACE EIGEN_MAX_STATIC_ALIGN_BYTES=16)
  set(KIWI_GAINS_STANDALONE ON)
  set(KIWI_NUMERIC_OPT -O2)
  add_subdirectory(${KIWI_ROOT}/model model)
  add_subdirectory(${KIWI_ROOT}/control control)
endif()

find_package(CLI11 CONFIG REQUIRED)  # Debian libcli11-dev
add_executable(kiwi-gains main.cpp)
target_link_libraries(kiwi-gains PRIVATE kiwi_control_design kiwi_model_params kiwi_warnings CLI11::CLI11)
