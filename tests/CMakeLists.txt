# Engine and end-to-end tests: one Catch2 executable per tests/test_*.cpp.
# End-to-end tests run the real CLI (ARCMAS_CLI) on the YAML under scenarios/.
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/fixtures/CMakeLists.txt")
  add_subdirectory(fixtures)
endif()

# Helpers shared by every test, compiled once.
add_library(arcmas_test_support STATIC support/test_support.cpp)
target_include_directories(arcmas_test_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/support")
target_link_libraries(arcmas_test_support PUBLIC arcmas_engine arcmas_catch_main fmt::fmt)
# The paths reach the tests through test_support's functions, so that they
# are compiled into one file and a build in another folder recompiles only it.
target_compile_definitions(arcmas_test_support PRIVATE
  ARCMAS_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ARCMAS_BINARY_DIR="${PROJECT_BINARY_DIR}"
  ARCMAS_TEST_PLUGIN_DIR="${CMAKE_CURRENT_BINARY_DIR}/fixtures"
  ARCMAS_CLI="$<TARGET_FILE:arcmas>")

# A full disk for the fault tests where no small tmpfs can be mounted.
add_library(arcmas_enospc_shim MODULE support/enospc_shim.c)
target_link_libraries(arcmas_enospc_shim PRIVATE ${CMAKE_DL_LIBS})
target_compile_definitions(arcmas_test_support PRIVATE
  ARCMAS_ENOSPC_SHIM="$<TARGET_FILE:arcmas_enospc_shim>")

# Labels (cmake/ArcmasTests.cmake): test_e2e_* and the tests below run the
# real CLI or build against the tree (e2e); test_live_server needs a real
# llama.cpp server (live_server); the others are unit tests. A test case
# tagged [slow] is labelled slow, whatever its executable.
set(_e2e_tests test_cli_plugins test_installed_prefix test_out_of_tree)

file(GLOB _tests CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
foreach(_src ${_tests})
  get_filename_component(_name "${_src}" NAME_WE)
  add_executable(${_name} "${_src}")
  target_link_libraries(${_name} PRIVATE arcmas_test_support)
  add_dependencies(${_name} arcmas arcmas_enospc_shim)
  # Tests of LLM architectures against the loopback test server (a stand-in)
  # and against a real llama.cpp server both speak HTTP through cpp-httplib.
  if(_name MATCHES "_llm|_live_server|_serve")
    if(NOT TARGET PkgConfig::ARCMAS_HTTPLIB)
      find_package(PkgConfig REQUIRED)
      pkg_check_modules(ARCMAS_HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
    endif()
  endif()
  if(_name MATCHES "_serve")
    # Its client asks `arcmas serve` over HTTP.
    target_link_libraries(${_name} PRIVATE PkgConfig::ARCMAS_HTTPLIB Threads::Threads)
  endif()
  if(_name STREQUAL "test_e2e_fmu")
    # It runs the test FMUs the fmu plant's and the barn's folders build.
    add_dependencies(${_name} fmu fmu_test_archives cowbarn_fmu_archives)
  endif()
  if(_name MATCHES "^test_design_")
    # The design floor's matrices are Eigen's (the engine links it privately).
    target_link_libraries(${_name} PRIVATE Eigen3::Eigen)
  endif()
  if(_name MATCHES "_llm")
    target_sources(${_name} PRIVATE support/llm_test_server.cpp)
    target_link_libraries(${_name} PRIVATE PkgConfig::ARCMAS_HTTPLIB Threads::Threads)
  endif()
  if(_name STREQUAL "test_per_sample_alloc")
    # It replaces the global operator new and delete with malloc and free;
    # GCC 12 at -O1 (not at -O3) takes the pairing for a mismatch and warns.
    arcmas_test_build_options(${_name} KEEP_OPTIMIZATION)
  else()
    arcmas_test_build_options(${_name})
  endif()
  if(_name STREQUAL "test_live_server")
    # Against a real llama.cpp server (tools/llama-peer.sh): alone, so that
    # the wall times it reports are the server's and no deadline is missed
    # for want of a core.
    target_link_libraries(${_name} PRIVATE PkgConfig::ARCMAS_HTTPLIB Threads::Threads)
    arcmas_discover_tests(${_name} LABEL live_server PREFIX "${_name}: "
                          PROPERTIES RUN_SERIAL TRUE ENVIRONMENT "ARCMAS_CHECK_CONTEXT=1")
    continue()
  endif()
  if(_name MATCHES "^test_e2e_" OR _name IN_LIST _e2e_tests)
    set(_label e2e)
  else()
    set(_label unit)
  endif()
  # Every context the host builds is checked against schemas/context.schema.json.
  arcmas_discover_tests(${_name} LABEL ${_label} PREFIX "${_name}: "
                        PROPERTIES ENVIRONMENT "ARCMAS_CHECK_CONTEXT=1")
endforeach()

# Bad input by class through the real CLI (tests/fuzz/fuzz_inputs.py): exit 2
# and one located line, or exit 0 where the input is legal; no signal, hang
# or stray run directory.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  arcmas_add_test(NAME "fuzz: bad input by class" LABEL e2e
                  COMMAND Python3::Interpreter "${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_inputs.py"
                          "$<TARGET_FILE:arcmas>" "${PROJECT_SOURCE_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/fuzz-work")
else()
  arcmas_skipped_test(NAME "fuzz: bad input by class" LABEL e2e
                      REASON "no Python 3 interpreter for tests/fuzz/fuzz_inputs.py (Debian: python3)")
endif()

# The barn's fit tools (scenarios/cowbarn/tools/): their objective, search
# and shared helpers on fixed inputs, by the interpreter the Python module's
# tests use (it has pytest), without a run and without writing bytecode
# beside the sources.
if(Python3_EXECUTABLE)
  arcmas_add_test(NAME "cowbarn tools: test_fit_rule_mas_unit" LABEL unit
                  COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider
                          "--basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest-fit-tools"
                          "${PROJECT_SOURCE_DIR}/scenarios/cowbarn/tools/test_fit_rule_mas_unit.py"
                  PROPERTIES ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
else()
  arcmas_skipped_test(NAME "cowbarn tools: test_fit_rule_mas_unit" LABEL unit
                      REASON "no Python 3 interpreter with pytest (Debian: python3, python3-pytest)")
endif()

# The notebook of examples/ (Case IIB with A and B, three seeds, through the
# Python module in-process), executed headless by Debian's jupyter-nbconvert
# with Debian's python3 kernel; its executed copy and its runs go to
# notebook-work/ in this build tree, never into the sources
# (tests/support/check_notebook.py).
find_program(ARCMAS_NBCONVERT jupyter-nbconvert)
if(ARCMAS_NBCONVERT AND Python3_Interpreter_FOUND AND TARGET arcmas_python)
  arcmas_add_test(NAME "notebook: examples/case_iib_notebook.ipynb runs headless" LABEL e2e
                  COMMAND Python3::Interpreter "${CMAKE_CURRENT_SOURCE_DIR}/support/check_notebook.py"
                          "${ARCMAS_NBCONVERT}" "${PROJECT_SOURCE_DIR}/examples/case_iib_notebook.ipynb"
                          "${CMAKE_BINARY_DIR}/python" "${CMAKE_CURRENT_BINARY_DIR}/notebook-work"
                  PROPERTIES TIMEOUT 1200)
elseif(NOT TARGET arcmas_python)
  arcmas_skipped_test(NAME "notebook: examples/case_iib_notebook.ipynb runs headless" LABEL e2e
                      REASON "the Python module is not built here (see python/CMakeLists.txt)")
else()
  arcmas_skipped_test(NAME "notebook: examples/case_iib_notebook.ipynb runs headless" LABEL e2e
                      REASON "no jupyter-nbconvert (Debian: jupyter-nbconvert, python3-ipykernel, python3-nbclient)")
endif()

# A libFuzzer harness for the YAML reader and the --set parser
# (tests/fuzz/libfuzzer), run for a bounded time. libFuzzer comes with
# clang (Debian 12: clang and libclang-rt-14-dev), not with GCC, so the
# harness is an external project built with clang, whatever compiler builds
# the rest; without a clang that links -fsanitize=fuzzer it is left out.
option(ARCMAS_LIBFUZZER "Build and run the libFuzzer harness of the YAML and --set parser (needs clang with libFuzzer)" ON)
set(ARCMAS_LIBFUZZER_SECONDS 60 CACHE STRING "How long the libFuzzer test runs [s]")
if(ARCMAS_LIBFUZZER)
  find_program(ARCMAS_CLANGXX NAMES clang++ clang++-16 clang++-15 clang++-14)
  set(_fuzz_ok FALSE)
  if(ARCMAS_CLANGXX)
    set(_probe "${CMAKE_CURRENT_BINARY_DIR}/libfuzzer-probe")
    file(WRITE "${_probe}.cpp"
         "#include <cstddef>\n#include <cstdint>\nextern \"C\" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }\n")
    execute_process(COMMAND "${ARCMAS_CLANGXX}" -fsanitize=fuzzer,address,undefined "${_probe}.cpp" -o "${_probe}"
                    RESULT_VARIABLE _fuzz_rc OUTPUT_QUIET ERROR_QUIET)
    if(_fuzz_rc EQUAL 0)
      set(_fuzz_ok TRUE)
    endif()
  endif()
  if(_fuzz_ok)
    include(ExternalProject)
    set(_fuzz_build "${CMAKE_CURRENT_BINARY_DIR}/libfuzzer")
    # The launcher may be a command of several words (the top CMakeLists.txt).
    string(REPLACE ";" "|" _fuzz_launcher "${CMAKE_CXX_COMPILER_LAUNCHER}")
    ExternalProject_Add(arcmas_libfuzzer
      SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/fuzz/libfuzzer"
      BINARY_DIR "${_fuzz_build}"
      LIST_SEPARATOR |
      CMAKE_ARGS -DCMAKE_CXX_COMPILER=${ARCMAS_CLANGXX} -DCMAKE_BUILD_TYPE=Release
                 -DARCMAS_SOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DCMAKE_CXX_COMPILER_LAUNCHER=${_fuzz_launcher}
      BUILD_ALWAYS ON
      INSTALL_COMMAND "")
    set(_fuzz_work "${CMAKE_CURRENT_BINARY_DIR}/libfuzzer-work")
    file(MAKE_DIRECTORY "${_fuzz_work}/corpus" "${_fuzz_work}/findings")
    # The seed corpus: the shipped scenarios and architectures, and a few
    # --set assignments; new inputs go to the work corpus, findings beside.
    arcmas_add_test(NAME "libfuzzer: YAML and --set parser" LABEL slow
                    COMMAND "${_fuzz_build}/fuzz_yaml" -seed=1 -max_total_time=${ARCMAS_LIBFUZZER_SECONDS}
                            -timeout=10 -rss_limit_mb=2048 -max_len=8192 -print_final_stats=1
                            "-artifact_prefix=${_fuzz_work}/findings/"
                            "${_fuzz_work}/corpus" "${PROJECT_SOURCE_DIR}/scenarios/cowbarn"
                            "${CMAKE_CURRENT_SOURCE_DIR}/fuzz/libfuzzer/seeds")
    # A longer fuzzing time than the slow label's timeout allows gets its own.
    math(EXPR _fuzz_timeout "${ARCMAS_LIBFUZZER_SECONDS} + 120")
    if(_fuzz_timeout GREATER ARCMAS_TEST_TIMEOUT_slow)
      set_tests_properties("libfuzzer: YAML and --set parser" PROPERTIES TIMEOUT ${_fuzz_timeout})
    endif()
  else()
    message(STATUS "libFuzzer harness left out: no clang++ that links -fsanitize=fuzzer "
                   "(Debian 12: apt-get install clang libclang-rt-14-dev)")
    arcmas_skipped_test(NAME "libfuzzer: YAML and --set parser" LABEL slow
                        REASON "no clang++ that links -fsanitize=fuzzer (Debian 12: clang libclang-rt-14-dev)")
  endif()
endif()

# The engine's floors (cmake/check_floors.cmake): the tree passes, and a
# fixture tree whose includes climb is refused line by line.
arcmas_add_test(NAME "floors: no include climbs the engine's floors" LABEL unit
                COMMAND "${CMAKE_COMMAND}" "-DARCMAS_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
                        -P "${PROJECT_SOURCE_DIR}/cmake/check_floors.cmake")
arcmas_add_test(NAME "floors: a climbing include is refused with its file and line" LABEL unit
                COMMAND "${CMAKE_COMMAND}" "-DFIXTURE=${CMAKE_CURRENT_SOURCE_DIR}/fixtures/floors_climbing"
                        "-DCHECK=${PROJECT_SOURCE_DIR}/cmake/check_floors.cmake"
                        -P "${CMAKE_CURRENT_SOURCE_DIR}/floors/expect_climbing.cmake")

# The documentation (tools/docs/): the generated reference pages match the
# CLI, the plugins and the schemas; every `arcmas COMMAND --option` the pages
# show exists; the site builds with `mkdocs build --strict`; every internal
# link and #anchor of the built site resolves; and every shell block of
# README.md and docs/ marked runnable runs as written.
# A check whose tool is missing (mkdocs) exits 77, reported as skipped,
# except where CI is set: there it fails.
if(Python3_Interpreter_FOUND)
  set(_docs_work "${CMAKE_CURRENT_BINARY_DIR}/docs-work")
  add_test(NAME "docs: generated reference is up to date"
           COMMAND Python3::Interpreter "${PROJECT_SOURCE_DIR}/tools/docs/gen_reference.py"
                   "$<TARGET_FILE:arcmas>" --plugin-dir "${PROJECT_BINARY_DIR}/plugins"
                   --check --out "${_docs_work}/reference")
  add_test(NAME "docs: documented commands and options exist"
           COMMAND Python3::Interpreter "${PROJECT_SOURCE_DIR}/tools/docs/gen_reference.py"
                   "$<TARGET_FILE:arcmas>" --check-commands)
  add_test(NAME "docs: mkdocs build --strict"
           COMMAND Python3::Interpreter "${PROJECT_SOURCE_DIR}/tools/docs/check_site.py"
                   build "${PROJECT_SOURCE_DIR}" "${_docs_work}/build")
  add_test(NAME "docs: links and anchors"
           COMMAND Python3::Interpreter "${PROJECT_SOURCE_DIR}/tools/docs/check_site.py"
                   links "${PROJECT_SOURCE_DIR}" "${_docs_work}/links")
  add_test(NAME "docs: runnable blocks"
           COMMAND Python3::Interpreter "${PROJECT_SOURCE_DIR}/tools/docs/run_blocks.py"
                   "$<TARGET_FILE:arcmas>" "${PROJECT_SOURCE_DIR}" "${_docs_work}/blocks")
  set_tests_properties("docs: generated reference is up to date"
                       "docs: documented commands and options exist" "docs: mkdocs build --strict"
                       "docs: links and anchors" "docs: runnable blocks"
                       PROPERTIES LABELS e2e SKIP_RETURN_CODE 77 TIMEOUT 900)
  # The blocks marked slow (the example campaign, the longer compares, the
  # benchmark), each page's runnable blocks before them run too; the
  # llama-peer blocks are the live_server tests' own.
  arcmas_add_test(NAME "docs: slow blocks" LABEL slow
                  COMMAND Python3::Interpreter "${PROJECT_SOURCE_DIR}/tools/docs/run_blocks.py" --slow
                          "$<TARGET_FILE:arcmas>" "${PROJECT_SOURCE_DIR}" "${_docs_work}/slow-blocks")
else()
  arcmas_skipped_test(NAME "docs: the documentation's checks" LABEL e2e
                      REASON "no Python 3 interpreter for tools/docs/ (Debian: python3)")
endif()

# Every test carries exactly one label (cmake/ArcmasTests.cmake).
string(REPLACE ";" "|" _labels "${ARCMAS_TEST_LABELS}")
arcmas_add_test(NAME "tests: every test has exactly one label" LABEL unit
                COMMAND "${CMAKE_COMMAND}" "-DCTEST=${CMAKE_CTEST_COMMAND}" "-DBUILD_DIR=${PROJECT_BINARY_DIR}"
                        "-DLABELS=${_labels}" -P "${CMAKE_CURRENT_SOURCE_DIR}/support/check_labels.cmake")

# tools/llama-peer.sh pins node-llama-cpp to one version and its tarball's
# SHA-512; a stand-in npm checks the refusal without the network.
arcmas_add_test(NAME "llama-peer: the pinned package's hash is checked" LABEL unit
                COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/llama_peer/check_pin.sh" "${PROJECT_SOURCE_DIR}")
