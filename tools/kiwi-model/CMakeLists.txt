# kiwi-model: the drivetrain model on the command line.
find_package(nlohmann_json 3 CONFIG REQUIRED)  # Debian nlohmann-json3-dev
add_executable(kiwi-model main.cpp paper.cpp)
target_link_libraries(kiwi-model PRIVATE kiwi_model kiwi_warnings kiwi_tool_cli nlohmann_json::nlohmann_json)
target_compile_definitions(kiwi-model PRIVATE KIWI_MODEL_DEFAULT_PARAMS="${KIWI_MODEL_PARAMS_DIR}/ethon-paper.csv")
