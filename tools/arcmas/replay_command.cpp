// arcmas replay RUN_DIR: the run again from its manifest and cassette, and
// whether it came out the same, byte for byte.
#include <memory>
#include <string>

#include <fmt/format.h>

#include "cli.hpp"
#include "run/replay.hpp"

namespace arcmas::cli {

namespace {

struct ReplayOptions {
  ReplayRequest request;
  std::string out;
};

ExitCode replay(ReplayOptions& o) {
  ReplayRequest req = o.request;
  if (!o.out.empty()) req.out = o.out;
  const ReplayOutcome r = replay_run(req);
  if (r.status != RunStatus::complete) {
    fmt::print(stderr, "error: {}\n", r.error);
    if (r.difference) fmt::print("not reproduced: first difference at {}\n", describe(*r.difference));
    if (!r.dir.empty()) fmt::print(stderr, "replay directory (failed): {}\n", r.dir.string());
    return r.status == RunStatus::bad_input ? kBadInput : kRunFailed;
  }
  fmt::print("replay directory: {}\n", r.dir.string());
  if (r.difference) {
    fmt::print("not reproduced: first difference at {}\n", describe(*r.difference));
    for (const auto& w : r.warnings) fmt::print("  (the {})\n", w);
    return kRunFailed;
  }
  fmt::print("reproduced byte for byte{}\n",
             r.warnings.empty() ? "" : fmt::format(" ({} plugin(s) changed, see the warnings)", r.warnings.size()));
  return kComplete;
}

}  // namespace

Command add_replay_command(CLI::App& app) {
  auto o = std::make_shared<ReplayOptions>();
  auto* cmd = app.add_subcommand(
      "replay", "Re-run a run from its directory, every LLM call answered from its cassette, and compare the outputs");
  cmd->add_option("run_dir", o->request.run_dir, "Run directory (manifest.json, llm/calls.jsonl)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out,-o", o->out, "Where the replay is written (default <RUN_DIR>-replay, replaced)");
  cmd->add_flag("--force", o->request.force,
                "Replace an existing run directory at --out (the default folder is always replaced)");
  cmd->add_flag("--strict", o->request.strict, "A plugin whose file hash differs from the manifest's is an error");
  cmd->footer("Exit codes: 0 reproduced byte for byte, 1 different (the first difference is named) or failed, 2 bad input.");
  return Command{cmd, [o] { return replay(*o); }};
}

const CommandRegistration kReplayCommand{70, add_replay_command};

}  // namespace arcmas::cli
