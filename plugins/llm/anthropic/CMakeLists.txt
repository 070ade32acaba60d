include("${CMAKE_CURRENT_SOURCE_DIR}/../common/llm_test_server.cmake")

arcmas_builtin_plugin(anthropic
  SOURCES anthropic.cpp ../common/llm_http.cpp ../common/endpoint_pool.cpp ../common/pooled_exchange.cpp
  SCHEMA anthropic.schema.json
  LIBRARIES CURL::libcurl
  INCLUDES "${CMAKE_CURRENT_SOURCE_DIR}/../common"
  TESTS tests/test_anthropic.cpp "${PROJECT_SOURCE_DIR}/tests/support/llm_test_server.cpp")

arcmas_llm_use_test_server(anthropic)

if(TARGET test_plugin_anthropic)
  # The campaign's budget: two backend instances sharing the engine's
  # request broker, as two runs of a sweep do (the plugin itself does not
  # link the engine).
  target_link_libraries(test_plugin_anthropic PRIVATE arcmas_engine)
endif()
