arcmas_builtin_plugin(replay
  SOURCES replay.cpp
  SCHEMA replay.schema.json
  LIBRARIES arcmas_codec
  TESTS tests/test_replay.cpp)
