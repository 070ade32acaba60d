// Helpers shared by the engine and end-to-end tests.
#pragma once

#include "arcmas/abi.h"
#include "skip_test.hpp"

#include <chrono>
#include <filesystem>
#include <map>
#include <optional>
#include <utility>
#include <string>
#include <vector>

namespace arcmas::test {

/** The repository root and build tree, as CMake configured them. */
std::filesystem::path source_dir();
std::filesystem::path binary_dir();
/** The arcmas CLI built with this tree. */
std::filesystem::path cli_path();
/** The folder of the deliberately broken and the small test plugins. */
std::filesystem::path test_plugin_dir();
/** The LD_PRELOAD library that fakes a full disk (tests/support/enospc_shim.c). */
std::filesystem::path enospc_shim();

struct CommandResult {
  int exit_code{-1};
  std::string output;  // stdout and stderr together
};

/** Run a shell command line, capturing its output and exit code. */
CommandResult run_command(const std::string& command_line);

/** A fresh, empty directory under the build tree, removed on destruction. */
class TempDir {
 public:
  explicit TempDir(const std::string& tag);
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/** `arcmas <args>` with the built CLI; args are passed to the shell as written. */
CommandResult run_cli(const std::string& args);

/** The Python interpreter with matplotlib that `arcmas plot` would find
 *  (python3, then Debian's /usr/bin/python3), or "" if there is none. */
std::string python_with_matplotlib();

/** A scenario or architecture file of the repository: scenario("case_iib")
 *  in scenarios/cowbarn/, scenario("minphase", "quadtank") in scenarios/quadtank/. */
std::filesystem::path scenario(const std::string& name, const std::string& plant = "cowbarn");

/** metrics.json of a run directory as {name: value}. */
std::map<std::string, double> read_metrics(const std::filesystem::path& run_dir);

using Metrics = std::map<std::string, double>;
/** Runs @p arch on @p scenario_name with seeds 1..n, each into dir/s<seed>
 *  (REQUIRE exit 0), and returns every run's metrics, seed 1 first. */
std::vector<Metrics> run_seeds(const std::filesystem::path& dir, const std::string& scenario_name,
                               const std::string& arch, int n);
/** The median of @p key over @p runs. */
double median(const std::vector<Metrics>& runs, const std::string& key);
/** The paper's Case IIB columns (T_min, T<0, C>1000, C>3000, heater, fan),
 *  one row per seed and the medians, as text for a WARN. */
std::string case_iib_table(const std::vector<Metrics>& runs);

/** The rows of a CSV file: header first. */
std::vector<std::vector<std::string>> read_csv(const std::filesystem::path& p);
/** The rows of CSV text: header first. */
std::vector<std::vector<std::string>> parse_csv(const std::string& text);

/** @p text up to and including its last newline. SIGKILL cannot be caught:
 *  when it lands while the kernel copies a line across a page boundary of
 *  the file, write(2) stops at that boundary and the last line is left
 *  unterminated. Readers of a killed run drop that tail; this is the same. */
std::string drop_torn_tail(const std::string& text);

/** Start @p program with @p args (each word one argument) as a child
 *  process, its stdout and stderr appended to @p output; returns its pid. */
int spawn_process(const std::string& program, const std::vector<std::string>& args,
                  const std::filesystem::path& output);
/** Start `arcmas <args>` as a child process with its output sent to
 *  /dev/null; returns its pid. */
int spawn_cli(const std::vector<std::string>& args);
/** SIGKILL @p pid after @p after (wall time) and reap it; true if it was
 *  still running (killed), false if it had already exited. */
bool kill_after(int pid, std::chrono::microseconds after);

/** The output files of a run directory (all but manifest.json), with the
 *  host's wall-clock "latency_s", the "endpoint" that answered and its
 *  "queue_wait_s" taken out of llm/calls.jsonl: what two runs
 *  of the same inputs and answers have byte for byte in common. With
 *  @p replayed, the cassette's "plugin" (the replay backend in a replay) is
 *  taken out too. A compressed file is decoded and named without its
 *  suffix, so a compressed run compares with a plain one. */
std::map<std::string, std::string> run_outputs(const std::filesystem::path& run_dir, bool replayed = false);

/** run_outputs() with the backend's measured latencies (the agents'
 *  "detail.latency_s" and the calls' "model_latency_s", wall times) and the
 *  server's token counts also taken out of the agents' records and the
 *  cassette: what two live runs of
 *  the same inputs and answers share. A line that does not parse is kept as
 *  it is, so that it shows as a difference. */
std::map<std::string, std::string> run_outputs_without_latencies(const std::filesystem::path& run_dir);

std::string read_file(const std::filesystem::path& p);
/** The run ids of the sweep or compare written to @p out, in its plan's
 *  order (its campaign.json). */
std::vector<std::string> plan_run_ids(const std::filesystem::path& out);
/** Every regular file below @p root, by its path relative to @p root. */
std::map<std::string, std::string> read_tree(const std::filesystem::path& root);
void write_file(const std::filesystem::path& p, const std::string& text);

/** A host for driving a plugin through its C ABI that records what the
 *  plugin reports (param_error calls and log lines). */
struct RecordingHost {
  std::vector<std::pair<std::string, std::string>> param_errors;
  std::vector<std::string> logs;
  arcmas_host host{};
  RecordingHost();
  RecordingHost(const RecordingHost&) = delete;
  RecordingHost& operator=(const RecordingHost&) = delete;
};

/** Sets ARCMAS_PLUGIN_PATH for one scope and restores the previous value. */
class ScopedPluginPath {
 public:
  explicit ScopedPluginPath(const std::string& value);
  ~ScopedPluginPath();
  ScopedPluginPath(const ScopedPluginPath&) = delete;
  ScopedPluginPath& operator=(const ScopedPluginPath&) = delete;

 private:
  std::optional<std::string> old_;
};

}  // namespace arcmas::test
