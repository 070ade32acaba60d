# The Python module `arcmas`: the engine library as a pybind11 extension
# (arcmas._arcmas) and the package around it (arcmas/*.py). Built into
# <build>/python/arcmas, so that PYTHONPATH=<build>/python imports it from
# the build tree, and installed into the prefix's site-packages.
#
# Debian's python3 is the one that has python3-numpy and python3-pandas: a
# python3 earlier on PATH without numpy (a pyenv or venv interpreter) is
# passed over for /usr/bin/python3, as `arcmas plot` passes it over for
# matplotlib. -DPython3_EXECUTABLE=... chooses another.
option(ARCMAS_BUILD_PYTHON "Build the Python module (needs pybind11-dev, python3-dev, python3-numpy)" ON)
if(NOT ARCMAS_BUILD_PYTHON)
  return()
endif()

set(_arcmas_numpy TRUE)
if(NOT Python3_EXECUTABLE)
  set(_arcmas_numpy FALSE)
  find_program(_arcmas_path_python3 python3)
  foreach(_candidate ${_arcmas_path_python3} /usr/bin/python3)
    if(EXISTS "${_candidate}")
      execute_process(COMMAND "${_candidate}" -c "import numpy" RESULT_VARIABLE _no_numpy OUTPUT_QUIET ERROR_QUIET)
      if(_no_numpy EQUAL 0)
        set(Python3_EXECUTABLE "${_candidate}" CACHE FILEPATH "The Python 3 of the arcmas module")
        set(_arcmas_numpy TRUE)
        break()
      endif()
    endif()
  endforeach()
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG QUIET)
set(_arcmas_py_missing "")
if(NOT _arcmas_numpy)
  set(_arcmas_py_missing "python3-numpy")
elseif(NOT Python3_FOUND)
  set(_arcmas_py_missing "python3-dev")
elseif(NOT pybind11_FOUND)
  set(_arcmas_py_missing "pybind11-dev")
endif()
if(_arcmas_py_missing)
  message(STATUS "arcmas: no Python module (Debian: ${_arcmas_py_missing})")
  if(ARCMAS_BUILD_TESTS)
    arcmas_skipped_test(NAME "python: the arcmas module" LABEL e2e
                        REASON "the Python module is not built here (Debian: ${_arcmas_py_missing})")
  endif()
  return()
endif()

# site-packages below the prefix, as the interpreter lays out a prefix
# (lib/python3.X/site-packages); PYTHONPATH names it for a prefix of one's own.
execute_process(COMMAND "${Python3_EXECUTABLE}" -c
                "import sysconfig; print(sysconfig.get_path('platlib', 'posix_prefix', vars={'platbase': '', 'base': ''}).lstrip('/'))"
                OUTPUT_VARIABLE _arcmas_site OUTPUT_STRIP_TRAILING_WHITESPACE)
set(ARCMAS_INSTALL_PYTHONDIR "${_arcmas_site}" CACHE STRING "The Python module's folder, relative to the prefix")

set(ARCMAS_PYTHON_BUILD_DIR "${CMAKE_BINARY_DIR}/python")
# NO_EXTRAS: no link-time optimisation (a long link for nothing the engine needs).
pybind11_add_module(arcmas_python MODULE NO_EXTRAS src/arcmas_module.cpp)
set_target_properties(arcmas_python PROPERTIES
  OUTPUT_NAME _arcmas
  LIBRARY_OUTPUT_DIRECTORY "${ARCMAS_PYTHON_BUILD_DIR}/arcmas"
  CXX_VISIBILITY_PRESET hidden)
target_link_libraries(arcmas_python PRIVATE arcmas_engine)
# The installed package finds bin/arcmas from its own folder, wherever the
# prefix was moved; in the build tree it uses the build's executable.
file(RELATIVE_PATH _arcmas_bin_from_package "${CMAKE_INSTALL_PREFIX}/${ARCMAS_INSTALL_PYTHONDIR}/arcmas"
     "${CMAKE_INSTALL_FULL_BINDIR}")
target_compile_definitions(arcmas_python PRIVATE
  ARCMAS_PY_BIN_FROM_PACKAGE="${_arcmas_bin_from_package}"
  ARCMAS_PY_BUILD_EXECUTABLE="$<TARGET_FILE:arcmas>")
add_dependencies(arcmas_programs arcmas_python)

file(GLOB ARCMAS_PYTHON_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/arcmas/*.py")
foreach(_py ${ARCMAS_PYTHON_SOURCES})
  get_filename_component(_name "${_py}" NAME)
  configure_file("${_py}" "${ARCMAS_PYTHON_BUILD_DIR}/arcmas/${_name}" COPYONLY)
endforeach()
install(TARGETS arcmas_python LIBRARY DESTINATION "${ARCMAS_INSTALL_PYTHONDIR}/arcmas")
install(FILES ${ARCMAS_PYTHON_SOURCES} DESTINATION "${ARCMAS_INSTALL_PYTHONDIR}/arcmas")

if(ARCMAS_BUILD_TESTS)
  # One CTest test per pytest file, run by the module's interpreter against
  # the build tree's package. pytest's exit 5 (no test collected) fails it.
  file(GLOB _arcmas_py_tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py")
  foreach(_test ${_arcmas_py_tests})
    get_filename_component(_stem "${_test}" NAME_WE)
    set(_label e2e)
    if(_stem MATCHES "_unit$")
      set(_label unit)
    endif()
    arcmas_add_test(NAME "python: ${_stem}" LABEL ${_label}
      COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider
              "--basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest-${_stem}" "${_test}"
      PROPERTIES ENVIRONMENT
        "PYTHONPATH=${ARCMAS_PYTHON_BUILD_DIR};ARCMAS_SOURCE_DIR=${PROJECT_SOURCE_DIR};ARCMAS_BINARY_DIR=${CMAKE_BINARY_DIR};ARCMAS_EXE=$<TARGET_FILE:arcmas>;CMAKE_COMMAND=${CMAKE_COMMAND}")
  endforeach()
endif()
