include("${CMAKE_CURRENT_SOURCE_DIR}/../common/llm_test_server.cmake")

arcmas_builtin_plugin(openai_compat
  SOURCES openai_compat.cpp ../common/llm_http.cpp ../common/endpoint_pool.cpp ../common/pooled_exchange.cpp
  SCHEMA openai_compat.schema.json
  LIBRARIES CURL::libcurl
  INCLUDES "${CMAKE_CURRENT_SOURCE_DIR}/../common"
  TESTS tests/test_openai_compat.cpp "${PROJECT_SOURCE_DIR}/tests/support/llm_test_server.cpp")

arcmas_llm_use_test_server(openai_compat)
