cmake_minimum_required(VERSION 3.25)
project(arcmas VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Deterministic co-simulation of selector-chain control with agent plugins")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# A second build of unchanged sources is a cache hit where ccache is installed
# (-DARCMAS_CCACHE=OFF builds without it).
option(ARCMAS_CCACHE "Compile through ccache when it is installed" ON)
find_program(ARCMAS_CCACHE_PROGRAM ccache)
# The tests' precompiled headers (ARCMAS_TEST_PCH) are cached only with
# these sloppiness settings; ccache checks the header's own content anyway.
if(ARCMAS_CCACHE AND ARCMAS_CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(_ccache "${CMAKE_COMMAND}" -E env "CCACHE_SLOPPINESS=pch_defines,time_macros"
      "${ARCMAS_CCACHE_PROGRAM}")
  set(CMAKE_C_COMPILER_LAUNCHER ${_ccache})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${_ccache})
endif()
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Results must not depend on the build machine: no fused multiply-add
# contraction, no fast-math, no -march=native.
add_compile_options(-ffp-contract=off -fno-fast-math)
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-Wall> $<$<COMPILE_LANGUAGE:CXX>:-Wextra>)

option(ARCMAS_BUILD_TESTS "Build the test suite" ON)
option(ARCMAS_BUILD_BENCH "Build the benchmarks" ON)

include(GNUInstallDirs)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(ArcmasPlugin)

find_package(SUNDIALS REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(valijson REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(CURL REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)

# Where built plugins land in the build tree; the engine searches here first.
set(ARCMAS_BUILD_PLUGIN_DIR "${CMAKE_BINARY_DIR}/plugins")
set(ARCMAS_INSTALL_PLUGIN_DIR "${CMAKE_INSTALL_LIBDIR}/arcmas/plugins")
# The data directory (share/) as seen from the executable's (bin/): the same
# in the build tree, where tools/ copies the plot script, and once installed.
file(RELATIVE_PATH ARCMAS_DATA_DIR_FROM_BIN "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_DATADIR}")
# An installed arcmas finds its plugins from its own executable, wherever the prefix was moved.
file(RELATIVE_PATH ARCMAS_PLUGIN_DIR_FROM_BIN "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_PREFIX}/${ARCMAS_INSTALL_PLUGIN_DIR}")

if(ARCMAS_BUILD_TESTS)
  enable_testing()
  find_package(Catch2 2 REQUIRED)
  include(Catch)
  include(ArcmasTests)
  add_library(arcmas_catch_main STATIC tests/catch_main.cpp)
  target_link_libraries(arcmas_catch_main PUBLIC Catch2::Catch2)
  # skip_test() (tests/support/skip_test.hpp) for the engine's and the plugins' tests.
  target_include_directories(arcmas_catch_main PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/tests/support")
  arcmas_add_test_pch()
endif()

# What the main job runs: the CLI and the built-in plugins (each plugin adds
# itself), without the tests; `cmake --build --preset release` builds this.
add_custom_target(arcmas_programs)

add_subdirectory(engine)
add_subdirectory(plugins)
add_subdirectory(tools)
add_subdirectory(python)

if(ARCMAS_BUILD_TESTS)
  add_subdirectory(tests)
endif()

install(DIRECTORY schemas/ DESTINATION ${CMAKE_INSTALL_DATADIR}/arcmas/schemas)
# The marker of an installed arcmas (engine/src/base/install_layout.hpp): its
# binary then searches only its own prefix and the folders the user names.
file(WRITE "${PROJECT_BINARY_DIR}/installed-marker"
     "This prefix holds an installed arcmas: its bin/arcmas searches only this prefix's plugins, schemas and data, "
     "and the folders named by ARCMAS_PLUGIN_PATH or a scenario's plugin_path.\n")
install(FILES "${PROJECT_BINARY_DIR}/installed-marker" DESTINATION ${CMAKE_INSTALL_DATADIR}/arcmas RENAME installed)
install(DIRECTORY scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/arcmas/scenarios)
# The shipped plugins' reference (made by `arcmas describe` through
# tools/docs/gen_reference.py; see docs/reference/plugins.md).
install(FILES docs/reference/plugins.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
