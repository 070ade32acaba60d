arcmas_builtin_plugin(emulated
  SOURCES emulated.cpp supervisor_answer.cpp monolith_answer.cpp
  SCHEMA emulated.schema.json
  TESTS tests/test_emulated.cpp
  LIBRARIES fmt::fmt)
