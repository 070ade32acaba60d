# arcmas_builtin_plugin(<name> SOURCES <files> [SCHEMA <json>] [LIBRARIES <libs>]
#                       [TESTS <files>])
# A plugin shipped with arcmas: built into the build tree's plugin folder,
# installed with the engine, and (with TESTS) given its own Catch2 test
# executable that compiles the plugin's sources together with its tests.
# Its kind is the name of the folder above its own (plugins/<kind>/<name>/).
function(arcmas_builtin_plugin name)
  cmake_parse_arguments(ARG "" "SCHEMA" "SOURCES;LIBRARIES;TESTS;INCLUDES" ${ARGN})
  get_filename_component(_kind_dir "${CMAKE_CURRENT_SOURCE_DIR}" DIRECTORY)
  get_filename_component(_kind "${_kind_dir}" NAME)
  set(_schema_args)
  if(ARG_SCHEMA)
    set(_schema_args SCHEMA ${ARG_SCHEMA})
  endif()
  arcmas_add_plugin(${name} KIND ${_kind} SOURCES ${ARG_SOURCES} ${_schema_args}
                    LIBRARIES ${ARG_LIBRARIES} OUTPUT_DIRECTORY "${ARCMAS_BUILD_PLUGIN_DIR}")
  target_include_directories(${name} PRIVATE ${ARG_INCLUDES})
  install(TARGETS ${name} LIBRARY DESTINATION ${ARCMAS_INSTALL_PLUGIN_DIR})
  add_dependencies(arcmas_programs ${name})
  if(ARCMAS_BUILD_TESTS AND ARG_TESTS)
    add_executable(test_plugin_${name} ${ARG_SOURCES} ${ARG_TESTS})
    target_link_libraries(test_plugin_${name} PRIVATE arcmas_sdk arcmas_catch_main ${ARG_LIBRARIES})
    target_include_directories(test_plugin_${name} PRIVATE
      "${CMAKE_CURRENT_BINARY_DIR}/${name}_generated" "${CMAKE_CURRENT_SOURCE_DIR}" ${ARG_INCLUDES})
    arcmas_test_build_options(test_plugin_${name})
    arcmas_discover_tests(test_plugin_${name} LABEL unit PREFIX "${name}: ")
  endif()
endfunction()

# Every folder plugins/<kind>/<name>/ with a CMakeLists.txt is one plugin.
# ARCMAS_SKIP_PLUGINS (a list of names) leaves some out of a development build.
set(ARCMAS_SKIP_PLUGINS "" CACHE STRING "Built-in plugins not to build (development only)")
file(GLOB _kinds LIST_DIRECTORIES true "${CMAKE_CURRENT_SOURCE_DIR}/*")
foreach(_kind ${_kinds})
  if(IS_DIRECTORY "${_kind}")
    file(GLOB _plugins LIST_DIRECTORIES true "${_kind}/*")
    foreach(_plugin ${_plugins})
      get_filename_component(_plugin_name "${_plugin}" NAME)
      if(EXISTS "${_plugin}/CMakeLists.txt" AND NOT _plugin_name IN_LIST ARCMAS_SKIP_PLUGINS)
        add_subdirectory("${_plugin}")
      endif()
    endforeach()
  endif()
endforeach()
