# The monolith ablation: one LLM call sets every MV. The answer schema is
# generated from the MVs, so the plugin serves any plant.
arcmas_builtin_plugin(llm_monolith
  SOURCES llm_monolith.cpp
  SCHEMA llm_monolith.schema.json
  TESTS tests/test_llm_monolith.cpp
  LIBRARIES fmt::fmt)
