# The LLM operator. It shares the rule law (rule_law.hpp) with the rule
# operator, and embeds the answer schema schemas/operator_output.schema.json
# as a string constant: it validates each answer against it and sends the
# same object to the backend as the request's "schema".
set(_output_schema "${PROJECT_SOURCE_DIR}/schemas/operator_output.schema.json")
file(READ "${_output_schema}" ARCMAS_OUTPUT_SCHEMA_TEXT)
configure_file(operator_output_schema.hpp.in
               "${CMAKE_CURRENT_BINARY_DIR}/llm_generated/operator_output_schema.hpp" @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_output_schema}")

arcmas_builtin_plugin(llm
  SOURCES llm.cpp
  SCHEMA llm.schema.json
  LIBRARIES fmt::fmt valijson
  INCLUDES "${CMAKE_CURRENT_SOURCE_DIR}/../rule"
  TESTS tests/test_llm.cpp)

# The tests render the shipped scenario's own templates.
if(TARGET test_plugin_llm)
  target_compile_definitions(test_plugin_llm PRIVATE
    ARCMAS_TEST_PROMPTS_DIR="${PROJECT_SOURCE_DIR}/scenarios/cowbarn/prompts")
endif()
