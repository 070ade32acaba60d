# arcmas_llm_use_test_server(<plugin>)
# Gives the plugin's test executable what tests/support/llm_test_server.cpp
# needs: its include directory, cpp-httplib (Debian ships it as a compiled
# library with build flags that must match) and threads.
include_guard(GLOBAL)

function(arcmas_llm_use_test_server name)
  if(NOT TARGET test_plugin_${name})
    return()
  endif()
  if(NOT TARGET PkgConfig::ARCMAS_HTTPLIB)
    find_package(PkgConfig REQUIRED)
    pkg_check_modules(ARCMAS_HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
  endif()
  target_include_directories(test_plugin_${name} PRIVATE "${PROJECT_SOURCE_DIR}/tests/support")
  target_link_libraries(test_plugin_${name} PRIVATE PkgConfig::ARCMAS_HTTPLIB Threads::Threads)
endfunction()
