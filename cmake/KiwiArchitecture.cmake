# Firmware links runtime control code only. At configure time, after every
# target exists, this writes the build's link graph (every target's direct
# LINK_LIBRARIES and INTERFACE_LINK_LIBRARIES), marking the firmware targets:
# those defined under firmware/ and boards/. The architecture tests then walk
# it (check_firmware_links.cmake): no firmware target may reach the control
# design or the scenarios, and only an image that simulates its own plant
# (target property KIWI_SIMULATED_PLANT) may reach the simulated drivetrain.
function(kiwi_collect_targets dir out)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(subdir IN LISTS subdirs)
    kiwi_collect_targets(${subdir} nested)
    list(APPEND targets ${nested})
  endforeach()
  set(${out} ${targets} PARENT_SCOPE)
endfunction()

function(kiwi_write_link_graph file)
  kiwi_collect_targets(${PROJECT_SOURCE_DIR} targets)
  set(graph "# Link graph of ${CMAKE_BINARY_DIR}, written by cmake/KiwiArchitecture.cmake\n")
  string(APPEND graph "forbidden kiwi_control_design\nforbidden kiwi_control_scenarios\nsimulation kiwi_control_sim\n")
  foreach(target IN LISTS targets)
    get_target_property(type ${target} TYPE)
    if(type STREQUAL "UTILITY")
      continue()
    endif()
    get_target_property(source_dir ${target} SOURCE_DIR)
    file(RELATIVE_PATH relative ${PROJECT_SOURCE_DIR} ${source_dir})
    if(relative MATCHES "^(firmware|boards)(/|$)")
      get_target_property(simulated ${target} KIWI_SIMULATED_PLANT)
      if(simulated)
        string(APPEND graph "firmware ${target} simulated-plant\n")
      else()
        string(APPEND graph "firmware ${target}\n")
      endif()
    endif()
    set(entries "")
    foreach(property LINK_LIBRARIES INTERFACE_LINK_LIBRARIES)
      get_target_property(value ${target} ${property})
      if(value)
        list(APPEND entries ${value})
      endif()
    endforeach()
    # Generator expressions ($<LINK_ONLY:x>, $<$<CONFIG:Debug>:x>): every
    # target named in one counts, whatever the condition.
    set(dependencies "")
    foreach(entry IN LISTS entries)
      string(REGEX MATCHALL "[A-Za-z0-9_.+:-]+" words "${entry}")
      foreach(word IN LISTS words)
        if(TARGET ${word})
          list(APPEND dependencies ${word})
        endif()
      endforeach()
    endforeach()
    list(REMOVE_DUPLICATES dependencies)
    foreach(dependency IN LISTS dependencies)
      string(APPEND graph "link ${target} ${dependency}\n")
    endforeach()
  endforeach()
  file(WRITE ${file} "${graph}")
endfunction()

set(KIWI_LINK_GRAPH ${CMAKE_BINARY_DIR}/architecture/link_graph.txt)
kiwi_write_link_graph(${KIWI_LINK_GRAPH})
set(check_links ${CMAKE_COMMAND} -P ${PROJECT_SOURCE_DIR}/cmake/check_firmware_links.cmake)
add_test(NAME architecture.firmware_links_runtime_only COMMAND ${check_links} ${KIWI_LINK_GRAPH})
set_tests_properties(architecture.firmware_links_runtime_only PROPERTIES LABELS "unit;architecture")
# The check must fail on a graph where firmware reaches design and simulation
# code (directly and through a library), and say which link does it.
set(bad_graph ${PROJECT_SOURCE_DIR}/cmake/architecture/bad_link_graph.txt)
add_test(NAME architecture.bad_graph_fails COMMAND ${check_links} ${bad_graph})
set_tests_properties(architecture.bad_graph_fails PROPERTIES LABELS "unit;architecture" WILL_FAIL TRUE)
add_test(NAME architecture.bad_graph_names_the_design_link COMMAND ${check_links} ${bad_graph})
set_tests_properties(architecture.bad_graph_names_the_design_link PROPERTIES LABELS "unit;architecture"
  PASS_REGULAR_EXPRESSION "kiwidrive-board links kiwi_control_design \\(kiwidrive-board -> kiwi_firmware_app -> kiwi_plant_model -> kiwi_control_design\\)")
add_test(NAME architecture.bad_graph_names_the_simulation_link COMMAND ${check_links} ${bad_graph})
set_tests_properties(architecture.bad_graph_names_the_simulation_link PROPERTIES LABELS "unit;architecture"
  PASS_REGULAR_EXPRESSION "kiwidrive-board links kiwi_control_sim \\(kiwidrive-board -> kiwi_firmware_app -> kiwi_plant_model -> kiwi_control_sim\\)")
