# The network's parsing and evaluation are shared with smart_chain
# (../common/selector_network.cpp).
arcmas_builtin_plugin(selector_chain
  SOURCES selector_chain.cpp ../common/selector_network.cpp
  SCHEMA selector_chain.schema.json
  INCLUDES "${CMAKE_CURRENT_SOURCE_DIR}/../common"
  TESTS tests/test_selector_chain.cpp)
