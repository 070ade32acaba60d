arcmas_builtin_plugin(selector_chain
  SOURCES selector_chain.cpp
  SCHEMA selector_chain.schema.json
  TESTS tests/test_selector_chain.cpp)
