# arcmas_add_plugin(<name> KIND <kind> SOURCES <files...> [SCHEMA <file.json>]
#                   [LIBRARIES <libs...>] [OUTPUT_DIRECTORY <dir>])
#
# Builds the shared object "<name>.so" as a MODULE library with hidden
# visibility and a version script, so `arcmas_plugin_entry` is its only export.
# KIND (required) is one of plant, operator, orchestrator, supervisor,
# controller, llm. It is checked here, and a plugin written with the C++ SDK
# gets ARCMAS_PLUGIN_KIND defined to the matching arcmas_kind, so that
# ARCMAS_PLUGIN() refuses to compile a class of another kind. (A plugin
# written against the C ABI alone fills in its descriptor itself; the engine
# checks its kind when it loads it.)
# SCHEMA, when given, is embedded as the string constant `<name>_param_schema`
# in the generated header "<name>_schema.hpp".
include_guard(GLOBAL)

set(_ARCMAS_PLUGIN_CMAKE_DIR "${CMAKE_CURRENT_LIST_DIR}")

function(arcmas_add_plugin name)
  cmake_parse_arguments(ARG "" "KIND;SCHEMA;OUTPUT_DIRECTORY" "SOURCES;LIBRARIES" ${ARGN})
  set(_kinds plant operator orchestrator supervisor controller llm)
  if(NOT ARG_KIND)
    message(FATAL_ERROR "arcmas_add_plugin(${name}): KIND is required (one of ${_kinds})")
  endif()
  if(NOT ARG_KIND IN_LIST _kinds)
    message(FATAL_ERROR "arcmas_add_plugin(${name}): unknown KIND '${ARG_KIND}'; expected one of ${_kinds}")
  endif()
  add_library(${name} MODULE ${ARG_SOURCES})
  string(TOUPPER "${ARG_KIND}" _kind_upper)
  target_compile_definitions(${name} PRIVATE ARCMAS_PLUGIN_KIND=ARCMAS_KIND_${_kind_upper})
  set_target_properties(${name} PROPERTIES ARCMAS_PLUGIN_KIND "${ARG_KIND}")
  set_target_properties(${name} PROPERTIES
    PREFIX ""
    OUTPUT_NAME "${name}"
    C_VISIBILITY_PRESET hidden
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  if(ARG_OUTPUT_DIRECTORY)
    set_target_properties(${name} PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${ARG_OUTPUT_DIRECTORY}")
  endif()
  target_link_options(${name} PRIVATE
    "LINKER:--version-script=${_ARCMAS_PLUGIN_CMAKE_DIR}/plugin.map" "LINKER:--no-undefined")
  if(TARGET arcmas::sdk)
    target_link_libraries(${name} PRIVATE arcmas::sdk)
  elseif(TARGET arcmas_sdk)
    target_link_libraries(${name} PRIVATE arcmas_sdk)
  else()
    message(FATAL_ERROR "arcmas_add_plugin(${name}): no arcmas::sdk target; "
                        "call find_package(arcmas) first")
  endif()
  if(ARG_LIBRARIES)
    target_link_libraries(${name} PRIVATE ${ARG_LIBRARIES})
  endif()
  if(ARG_SCHEMA)
    get_filename_component(_schema "${ARG_SCHEMA}" ABSOLUTE)
    file(READ "${_schema}" _text)
    set(_gen "${CMAKE_CURRENT_BINARY_DIR}/${name}_generated/${name}_schema.hpp")
    set(ARCMAS_SCHEMA_NAME "${name}")
    set(ARCMAS_SCHEMA_TEXT "${_text}")
    configure_file("${_ARCMAS_PLUGIN_CMAKE_DIR}/plugin_schema.hpp.in" "${_gen}" @ONLY)
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_schema}")
    target_include_directories(${name} PRIVATE "${CMAKE_CURRENT_BINARY_DIR}/${name}_generated")
  endif()
endfunction()
