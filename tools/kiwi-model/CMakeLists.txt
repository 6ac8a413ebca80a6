# kiwi-model: the drivetrain model on the command line.
find_package(CLI11 CONFIG REQUIRED)           # Debian libcli11-dev
find_package(nlohmann_json 3 CONFIG REQUIRED)  # Debian nlohmann-json3-dev
add_executable(kiwi-model main.cpp paper.cpp)
target_link_libraries(kiwi-model PRIVATE kiwi_model kiwi_warnings CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(kiwi-model PRIVATE KIWI_MODEL_DEFAULT_PARAMS="${KIWI_MODEL_PARAMS_DIR}/ethon-paper.csv")
# The command-line convention shared with kiwi-gains.
target_include_directories(kiwi-model PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../kiwi-gains)
