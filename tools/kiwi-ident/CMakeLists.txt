# kiwi-ident: identification and validation on the host. The procedure's
# excitations and their simulation on kiwi-plant's drivetrain are a library of
# their own, for the tests to run the procedure without a drive.
add_library(kiwi_ident_procedure STATIC procedure.cpp)
target_include_directories(kiwi_ident_procedure PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(kiwi_ident_procedure PUBLIC kiwi_ident kiwi_plant_model PRIVATE kiwi_warnings)
target_compile_options(kiwi_ident_procedure PRIVATE ${KIWI_NUMERIC_OPT})

add_executable(kiwi-ident main.cpp)
target_link_libraries(kiwi-ident PRIVATE kiwi_ident_procedure kiwi_warnings kiwi_tool_cli)
