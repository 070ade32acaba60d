// Tests that drive CMake themselves (an install, an out-of-tree build):
// quoting, a command that must succeed, and a configure line that uses the
// same CMake, generator and compiler as this build. The CMake settings
// come from compile definitions the test's target sets
// (tests/fixtures/CMakeLists.txt), so this header is included, not linked.
#pragma once

#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include "campaign/slurm_script.hpp"
#include "test_support.hpp"

#ifndef ARCMAS_CMAKE_COMMAND
#define ARCMAS_CMAKE_COMMAND "cmake"
#endif

namespace arcmas::test {

/** @p s quoted for the shell. */
inline std::string sh(const std::string& s) { return arcmas::shell_quote(s); }

/** The CMake that configured this build, quoted. */
inline std::string cmake() { return sh(ARCMAS_CMAKE_COMMAND); }

/** Runs @p cmd and requires it to succeed, showing its output if not. */
inline void run_ok(const std::string& cmd) {
  const auto r = run_command(cmd);
  INFO("$ " << cmd << "\n"
            << r.output);
  REQUIRE(r.exit_code == 0);
}

/** `cmake -S source -B build` in Release against the package in @p prefix. */
inline std::string configure_against(const std::filesystem::path& source, const std::filesystem::path& build,
                                     const std::filesystem::path& prefix) {
  std::string configure = cmake() + " -S " + sh(source.string()) + " -B " + sh(build.string()) +
                          " -DCMAKE_PREFIX_PATH=" + sh(prefix.string()) + " -DCMAKE_BUILD_TYPE=Release";
#ifdef ARCMAS_CMAKE_GENERATOR
  configure += " -G " + sh(ARCMAS_CMAKE_GENERATOR);
#endif
#ifdef ARCMAS_CXX_COMPILER
  configure += " -DCMAKE_CXX_COMPILER=" + sh(ARCMAS_CXX_COMPILER);
#endif
  return configure;
}

}  // namespace arcmas::test
