// The main of every Catch2 test executable: Catch2's own, except that a run
// which failed nothing but skipped something (skip_test) exits 77, so that
// CTest reports it "Skipped" (cmake/ArcmasTests.cmake sets SKIP_RETURN_CODE).
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include "skip_test.hpp"

#include <cstdlib>
#include <iostream>

namespace arcmas::test {

namespace {
int skips = 0;
}

void skip_test(const std::string& reason, std::source_location where) {
  const std::string at = std::string(where.file_name()) + ":" + std::to_string(where.line()) + ": ";
  if (std::getenv("CI")) FAIL(at << "CI is set, and this cannot run here: " << reason);
  std::cout << at << "skipped: " << reason << std::endl;
  ++skips;
}

int skips_recorded() { return skips; }

}  // namespace arcmas::test

int main(int argc, char* argv[]) {
  const int failed = Catch::Session().run(argc, argv);
  if (failed == 0 && arcmas::test::skips_recorded() > 0) return arcmas::test::skip_exit_code;
  return failed;
}
