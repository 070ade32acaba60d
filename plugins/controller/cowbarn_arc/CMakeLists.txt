# The PI block is shared with the "pi" operator, so both architectures run
# the same arithmetic.
arcmas_builtin_plugin(cowbarn_arc
  SOURCES cowbarn_arc.cpp
  SCHEMA cowbarn_arc.schema.json
  INCLUDES "${CMAKE_CURRENT_SOURCE_DIR}/../../operator/pi"
  TESTS tests/test_cowbarn_arc.cpp)

# The equivalence test also loads the built pi and selector_chain plugins
# and runs Architecture B next to this controller.
if(TARGET test_plugin_cowbarn_arc)
  add_dependencies(test_plugin_cowbarn_arc pi selector_chain)
  target_link_libraries(test_plugin_cowbarn_arc PRIVATE ${CMAKE_DL_LIBS})
  target_compile_definitions(test_plugin_cowbarn_arc PRIVATE
    ARCMAS_PLUGIN_BUILD_DIR="${ARCMAS_BUILD_PLUGIN_DIR}")
endif()
