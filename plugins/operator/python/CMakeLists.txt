# The python operator: an operator agent written in Python, run by an
# interpreter embedded in the plugin (pybind11's embed, Debian's
# pybind11-dev and python3-dev). It shares the rule law and the poll
# context with the rule and llm operators (../rule).
# Debian's Python (python3-dev, and the numpy and pandas an agent may use
# come from Debian too), not whichever python3 is first on the PATH.
if(NOT Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python interpreter the python operator embeds")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Embed)
find_package(pybind11 CONFIG)
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "python operator: not built (needs python3-dev and pybind11-dev)")
  return()
endif()

arcmas_builtin_plugin(python
  SOURCES python.cpp interpreter.cpp
  SCHEMA python.schema.json
  LIBRARIES pybind11::embed fmt::fmt ${CMAKE_DL_LIBS}
  INCLUDES "${CMAKE_CURRENT_SOURCE_DIR}/../rule"
  TESTS tests/test_python.cpp)

if(TARGET test_plugin_python)
  target_compile_definitions(test_plugin_python PRIVATE
    ARCMAS_TEST_AGENTS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/tests/agents"
    ARCMAS_TEST_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples/python_agents")
endif()

# In a process that runs Python already (python3 itself here, loading the
# plugin with ctypes), the plugin uses that interpreter.
if(ARCMAS_BUILD_TESTS)
  arcmas_add_test(NAME "python: in a python3 process the plugin uses its interpreter" LABEL unit
                  COMMAND Python3::Interpreter "${CMAKE_CURRENT_SOURCE_DIR}/tests/host_is_python.py"
                          "$<TARGET_FILE:python>" "${CMAKE_CURRENT_SOURCE_DIR}/tests/agents")
endif()
