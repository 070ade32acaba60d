arcmas_builtin_plugin(cowbarn
  SOURCES cowbarn.cpp
  SCHEMA cowbarn.schema.json
  TESTS tests/test_cowbarn.cpp)
