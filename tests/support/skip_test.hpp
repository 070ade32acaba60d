// A test that cannot run here for want of a tool (a browser, Slurm, a Python
// module, a prepared llama-server) is reported "Skipped" by CTest, not
// "Passed", and fails under CI, where tools/install-deps.sh installs them all.
#pragma once

#include <source_location>
#include <string>

namespace arcmas::test {

/** Records that the calling test case skips what needs @p reason's tool:
 *  prints "<file>:<line>: skipped: <reason>" and, once the run ends with no failure,
 *  the test executable exits 77, which CTest reports as "Skipped"
 *  (SKIP_RETURN_CODE). With the environment variable CI set it FAILs instead.
 *  The caller returns, or goes on with what it can check without the tool.
 *  Both the line and the failure name the caller's file and line. */
void skip_test(const std::string& reason, std::source_location where = std::source_location::current());

/** How many skips this process recorded. */
int skips_recorded();

/** The exit code of a test run that skipped something and failed nothing. */
inline constexpr int skip_exit_code = 77;

}  // namespace arcmas::test
