# Engine and end-to-end tests: one Catch2 executable per tests/test_*.cpp.
# End-to-end tests run the real CLI (ARCMAS_CLI) on the YAML under scenarios/.
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/fixtures/CMakeLists.txt")
  add_subdirectory(fixtures)
endif()

# Helpers shared by every test, compiled once.
add_library(arcmas_test_support STATIC support/test_support.cpp)
target_include_directories(arcmas_test_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/support")
target_link_libraries(arcmas_test_support PUBLIC arcmas_engine arcmas_catch_main fmt::fmt)
target_compile_definitions(arcmas_test_support PUBLIC
  ARCMAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ARCMAS_BINARY_DIR="${PROJECT_BINARY_DIR}"
  ARCMAS_TEST_PLUGIN_DIR="${CMAKE_CURRENT_BINARY_DIR}/fixtures"
  ARCMAS_CLI="$<TARGET_FILE:arcmas>")

# A full disk for the fault tests where no small tmpfs can be mounted.
add_library(arcmas_enospc_shim MODULE support/enospc_shim.c)
target_link_libraries(arcmas_enospc_shim PRIVATE ${CMAKE_DL_LIBS})
target_compile_definitions(arcmas_test_support PUBLIC
  ARCMAS_ENOSPC_SHIM="$<TARGET_FILE:arcmas_enospc_shim>")

file(GLOB _tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
foreach(_src ${_tests})
  get_filename_component(_name "${_src}" NAME_WE)
  add_executable(${_name} "${_src}")
  target_link_libraries(${_name} PRIVATE arcmas_test_support)
  add_dependencies(${_name} arcmas arcmas_enospc_shim)
  # Tests of LLM architectures against the loopback test server (a stand-in).
  if(_name MATCHES "_llm")
    if(NOT TARGET PkgConfig::ARCMAS_HTTPLIB)
      find_package(PkgConfig REQUIRED)
      pkg_check_modules(ARCMAS_HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
    endif()
    target_sources(${_name} PRIVATE support/llm_test_server.cpp)
    target_link_libraries(${_name} PRIVATE PkgConfig::ARCMAS_HTTPLIB Threads::Threads)
  endif()
  # Every context the host builds is checked against schemas/context.schema.json.
  catch_discover_tests(${_name} TEST_PREFIX "${_name}: " PROPERTIES TIMEOUT 900
                       ENVIRONMENT "ARCMAS_CHECK_CONTEXT=1")
endforeach()

# Bad input by class through the real CLI (tests/fuzz/fuzz_inputs.py): exit 2
# and one located line, or exit 0 where the input is legal; no signal, hang
# or stray run directory.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME "fuzz: bad input by class"
           COMMAND Python3::Interpreter "${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_inputs.py"
                   "$<TARGET_FILE:arcmas>" "${PROJECT_SOURCE_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/fuzz-work")
  set_tests_properties("fuzz: bad input by class" PROPERTIES TIMEOUT 300)
endif()
