# The labels and timeouts of arcmas's CTest tests, in one place.
#
# Every test carries exactly one label, and its label sets its timeout [s]:
#   unit         one source, class or plugin, in process: seconds
#   e2e          the real CLI on real YAML, or a build against the tree
#   slow         whatever takes more than about a minute on 2 cores (the
#                resume kill loops, the real Slurm cluster, libFuzzer, ...):
#                a Catch2 test case says so with the tag [slow]
#   live_server  against a real llama.cpp server (tools/llama-peer.sh prepare);
#                run alone, so that the wall times it reports are the server's
#
# A test that cannot run here for want of a tool exits with 77, which CTest
# reports as "Skipped" (Catch2 tests: skip_test() in tests/support/skip_test.hpp
# and the exit code of tests/catch_main.cpp; scripts exit 77 themselves). Under
# CI (the environment variable CI set) the same test fails instead.
#
#   ctest --preset release                    every test
#   ctest --preset unit | e2e | slow | live   one label
#   ctest --preset release -L unit            the same by hand
include_guard(GLOBAL)

set(ARCMAS_TEST_LABELS unit e2e slow live_server)
set(ARCMAS_TEST_TIMEOUT_unit 120)
set(ARCMAS_TEST_TIMEOUT_e2e 600)
set(ARCMAS_TEST_TIMEOUT_slow 1800)
set(ARCMAS_TEST_TIMEOUT_live_server 900)
set(ARCMAS_TEST_SKIP_RETURN_CODE 77)

# arcmas_test_properties(<out-var> <label>)
# The CTest properties every test of <label> gets: the label, its timeout and
# the skip exit code. A label not in ARCMAS_TEST_LABELS stops the configure.
function(arcmas_test_properties out label)
  if(NOT label IN_LIST ARCMAS_TEST_LABELS)
    message(FATAL_ERROR "test label '${label}': expected one of ${ARCMAS_TEST_LABELS}")
  endif()
  set(${out} LABELS ${label} TIMEOUT ${ARCMAS_TEST_TIMEOUT_${label}}
      SKIP_RETURN_CODE ${ARCMAS_TEST_SKIP_RETURN_CODE} PARENT_SCOPE)
endfunction()

# arcmas_add_test(NAME <name> LABEL <label> COMMAND <command...>
#                 [PROPERTIES <more CTest properties...>])
# add_test() with the label's properties, for tests that are scripts or
# programs of their own rather than Catch2 executables.
function(arcmas_add_test)
  cmake_parse_arguments(ARG "" "NAME;LABEL" "COMMAND;PROPERTIES" ${ARGN})
  if(NOT ARG_NAME OR NOT ARG_LABEL OR NOT ARG_COMMAND)
    message(FATAL_ERROR "arcmas_add_test: NAME, LABEL and COMMAND are required")
  endif()
  arcmas_test_properties(_props ${ARG_LABEL})
  add_test(NAME "${ARG_NAME}" COMMAND ${ARG_COMMAND})
  set_tests_properties("${ARG_NAME}" PROPERTIES ${_props} ${ARG_PROPERTIES})
endfunction()

# arcmas_skipped_test(NAME <name> LABEL <label> REASON <why>)
# Stands in for a test that cannot be built here (e.g. no clang for
# libFuzzer): CTest reports it "Skipped" with the reason, or "Failed" under CI.
function(arcmas_skipped_test)
  cmake_parse_arguments(ARG "" "NAME;LABEL;REASON" "" ${ARGN})
  arcmas_add_test(NAME "${ARG_NAME}" LABEL ${ARG_LABEL}
                  COMMAND sh "${PROJECT_SOURCE_DIR}/tests/support/skip_test.sh" "${ARG_REASON}")
endfunction()

# arcmas_discover_tests(<target> LABEL <label> PREFIX <prefix>
#                       [PROPERTIES <more CTest properties...>])
# catch_discover_tests() for one Catch2 executable: each test case is a CTest
# test named "<prefix><case>", labelled <label>, except the cases tagged
# [slow] in <target>'s test_*.cpp sources, which are labelled slow.
function(arcmas_discover_tests target)
  cmake_parse_arguments(ARG "" "LABEL;PREFIX" "PROPERTIES" ${ARGN})
  arcmas_test_properties(_props ${ARG_LABEL})
  set(_common TEST_PREFIX "${ARG_PREFIX}" EXTRA_ARGS --warn NoTests)
  # Only executables with both kinds of case are listed twice: a list that
  # matches no case makes catch_discover_tests warn.
  set(_cases 0)
  set(_slow 0)
  if(NOT ARG_LABEL STREQUAL "slow" AND NOT ARG_LABEL STREQUAL "live_server")
    get_target_property(_sources ${target} SOURCES)
    get_target_property(_dir ${target} SOURCE_DIR)
    foreach(_src ${_sources})
      if(NOT IS_ABSOLUTE "${_src}")
        set(_src "${_dir}/${_src}")
      endif()
      get_filename_component(_base "${_src}" NAME)
      if(_base MATCHES "^test_.*\\.cpp$" AND EXISTS "${_src}")
        # A tag added or removed takes effect at the next build.
        set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_src}")
        file(STRINGS "${_src}" _case_lines REGEX "TEST_CASE(_METHOD)?\\(")
        file(STRINGS "${_src}" _slow_lines REGEX "\"[^\"]*\\[slow\\][^\"]*\"")
        list(LENGTH _case_lines _n)
        math(EXPR _cases "${_cases} + ${_n}")
        list(LENGTH _slow_lines _n)
        math(EXPR _slow "${_slow} + ${_n}")
      endif()
    endforeach()
  endif()
  if(_slow GREATER 0 AND _slow GREATER_EQUAL _cases)
    arcmas_test_properties(_props slow)
    catch_discover_tests(${target} ${_common} PROPERTIES ${_props} ${ARG_PROPERTIES})
  elseif(_slow GREATER 0)
    arcmas_test_properties(_slow_props slow)
    catch_discover_tests(${target} ${_common} TEST_SPEC "~[slow]" PROPERTIES ${_props} ${ARG_PROPERTIES})
    catch_discover_tests(${target} ${_common} TEST_SPEC "[slow]" PROPERTIES ${_slow_props} ${ARG_PROPERTIES})
  else()
    catch_discover_tests(${target} ${_common} PROPERTIES ${_props} ${ARG_PROPERTIES})
  endif()
endfunction()

# Cheaper test builds. About ninety test executables each compile Catch2,
# nlohmann/json and fmt again; most of their time goes to the optimiser, not
# to the tests' speed (the engine they link is built as configured).
#   ARCMAS_TEST_PCH        the shared headers precompiled once, for all tests
#   ARCMAS_TEST_OPTIMIZE   the optimisation of the tests' own code outside
#                          Debug builds ("" keeps the build type's)
option(ARCMAS_TEST_PCH "Precompile the headers every test includes" ON)
set(ARCMAS_TEST_OPTIMIZE "-O1" CACHE STRING "Optimisation flag of the test executables outside Debug builds")

# Two holders of the precompiled headers: GCC uses a precompiled header only
# where the same macros are defined, and fmt's targets define FMT_SHARED.
function(_arcmas_test_pch_holder name)
  add_executable(${name} "${PROJECT_SOURCE_DIR}/tests/support/test_pch.cpp")
  target_link_libraries(${name} PRIVATE arcmas_catch_main nlohmann_json::nlohmann_json ${ARGN})
  _arcmas_test_options(${name})
  target_precompile_headers(${name} PRIVATE "${PROJECT_SOURCE_DIR}/tests/support/test_pch.hpp")
endfunction()

# arcmas_add_test_pch(): the two holders, once, after arcmas_catch_main.
function(arcmas_add_test_pch)
  if(ARCMAS_TEST_PCH)
    _arcmas_test_pch_holder(arcmas_test_pch_fmt fmt::fmt)
    _arcmas_test_pch_holder(arcmas_test_pch_plain)
  endif()
endfunction()

function(_arcmas_test_options target)
  if(ARCMAS_TEST_OPTIMIZE)
    target_compile_options(${target} PRIVATE "$<$<NOT:$<CONFIG:Debug>>:${ARCMAS_TEST_OPTIMIZE}>")
  endif()
endfunction()

# arcmas_test_build_options(<target> [KEEP_OPTIMIZATION])
# What every test executable gets: ARCMAS_TEST_OPTIMIZE and, with
# ARCMAS_TEST_PCH, the precompiled headers of the holder whose macros match;
# with KEEP_OPTIMIZATION neither.
function(arcmas_test_build_options target)
  cmake_parse_arguments(ARG "KEEP_OPTIMIZATION" "" "" ${ARGN})
  # The precompiled headers are built at ARCMAS_TEST_OPTIMIZE: GCC 12 fails
  # (an internal error) on a -O3 source that uses a -O1 precompiled header.
  if(ARG_KEEP_OPTIMIZATION)
    return()
  endif()
  _arcmas_test_options(${target})
  if(NOT ARCMAS_TEST_PCH)
    return()
  endif()
  get_target_property(_libs ${target} LINK_LIBRARIES)
  if("fmt::fmt" IN_LIST _libs OR "arcmas_test_support" IN_LIST _libs)
    target_precompile_headers(${target} REUSE_FROM arcmas_test_pch_fmt)
  else()
    target_precompile_headers(${target} REUSE_FROM arcmas_test_pch_plain)
  endif()
endfunction()
