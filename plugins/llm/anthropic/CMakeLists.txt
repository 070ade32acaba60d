include("${CMAKE_CURRENT_SOURCE_DIR}/../common/llm_test_server.cmake")

arcmas_builtin_plugin(anthropic
  SOURCES anthropic.cpp ../common/llm_http.cpp
  SCHEMA anthropic.schema.json
  LIBRARIES CURL::libcurl
  INCLUDES "${CMAKE_CURRENT_SOURCE_DIR}/../common"
  TESTS tests/test_anthropic.cpp "${PROJECT_SOURCE_DIR}/tests/support/llm_test_server.cpp")

arcmas_llm_use_test_server(anthropic)
