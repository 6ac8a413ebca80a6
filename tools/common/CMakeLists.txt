# The host tools' command-line convention over CLI11 (Debian libcli11-dev):
# one header that every tool links, so each parses, reports usage errors and
# ends on an error the same way.
find_package(CLI11 CONFIG REQUIRED)
add_library(kiwi_tool_cli INTERFACE)
target_include_directories(kiwi_tool_cli INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(kiwi_tool_cli INTERFACE CLI11::CLI11)
