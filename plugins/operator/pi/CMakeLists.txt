arcmas_builtin_plugin(pi
  SOURCES pi.cpp
  SCHEMA pi.schema.json
  TESTS tests/test_pi.cpp)
