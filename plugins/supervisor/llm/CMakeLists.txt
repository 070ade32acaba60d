# The LLM supervisor. It reads the regime rules as the scheduled supervisor
# does (sdk/regime_rules.hpp): they travel in every request, for a stand-in.
arcmas_builtin_plugin(llm_supervisor
  SOURCES llm_supervisor.cpp
  SCHEMA llm_supervisor.schema.json
  TESTS tests/test_llm_supervisor.cpp
  LIBRARIES fmt::fmt)
