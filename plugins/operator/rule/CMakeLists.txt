# The banded rule operator. Its law lives in rule_law.hpp, which the llm
# operator includes as well.
arcmas_builtin_plugin(rule
  SOURCES rule.cpp
  SCHEMA rule.schema.json
  TESTS tests/test_rule.cpp)
