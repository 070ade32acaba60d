# The smart orchestrator. It evaluates selector_chain's network through the
# same code (../common/selector_network.cpp) and adds dwell and trend
# anticipation; README.md states the rules and their units.
#
# Its schema takes selector_chain's "mvs" and stage definitions, so the two
# accept the same network.
set(_sc_schema "${CMAKE_CURRENT_SOURCE_DIR}/../selector_chain/selector_chain.schema.json")
set(_own_schema "${CMAKE_CURRENT_SOURCE_DIR}/smart_chain.schema.json")
file(READ "${_sc_schema}" _sc)
file(READ "${_own_schema}" _own)
string(JSON _mvs GET "${_sc}" properties mvs)
string(JSON _own SET "${_own}" properties mvs "${_mvs}")
string(JSON _defs GET "${_sc}" definitions)
string(JSON _own SET "${_own}" definitions "${_defs}")
set(_merged "${CMAKE_CURRENT_BINARY_DIR}/smart_chain_merged.schema.json")
file(WRITE "${_merged}" "${_own}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_sc_schema}" "${_own_schema}")

arcmas_builtin_plugin(smart_chain
  SOURCES smart_chain.cpp dwell_rule.cpp trend_bias.cpp cv_rate.cpp ../common/selector_network.cpp
  SCHEMA "${_merged}"
  INCLUDES "${CMAKE_CURRENT_SOURCE_DIR}/../common"
  TESTS tests/test_smart_chain.cpp tests/test_smart_chain_priority.cpp)
