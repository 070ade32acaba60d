arcmas_builtin_plugin(scheduled_supervisor
  SOURCES scheduled.cpp
  SCHEMA scheduled.schema.json
  TESTS tests/test_scheduled.cpp)
