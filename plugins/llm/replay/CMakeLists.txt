arcmas_builtin_plugin(replay
  SOURCES replay.cpp
  SCHEMA replay.schema.json
  TESTS tests/test_replay.cpp)
