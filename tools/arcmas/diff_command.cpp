// arcmas diff RUN_A RUN_B: where two runs part (see report/run_diff.hpp).
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli.hpp"
#include "report/run_diff.hpp"

namespace arcmas::cli {

namespace {

struct DiffOptions {
  RunDiffRequest request;
  std::string signals;
  bool json{false};
};

ExitCode diff(DiffOptions& o) {
  RunDiffRequest req = o.request;
  std::string item;
  for (std::size_t i = 0; i <= o.signals.size(); ++i) {
    if (i == o.signals.size() || o.signals[i] == ',') {
      if (!item.empty()) req.signals.push_back(item);
      item.clear();
    } else {
      item += o.signals[i];
    }
  }
  if (!(req.tol >= 0)) {
    fmt::print(stderr, "error: --tol: expected a number >= 0\n");
    return kBadInput;
  }
  RunDiff d;
  try {
    d = diff_runs(req);
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return kBadInput;
  }
  if (o.json)
    fmt::print("{}\n", d.to_json().dump(2));
  else
    fmt::print("{}", d.to_text(req.a.string(), req.b.string()));
  return d.identical() ? kComplete : kRunFailed;
}

}  // namespace

Command add_diff_command(CLI::App& app) {
  auto o = std::make_shared<DiffOptions>();
  auto* cmd = app.add_subcommand("diff", "Where two runs part: inputs, trajectories, every log, metrics");
  cmd->add_option("run_a", o->request.a, "First run directory")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("run_b", o->request.b, "Second run directory")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--signals", o->signals, "Trajectory columns to compare, comma-separated (default: all)");
  cmd->add_option("--tol", o->request.tol, "Absolute tolerance on numeric columns (default 0)");
  cmd->add_flag("--all", o->request.all,
                "List every trajectory column that diverges and every log member that differs, each at its "
                "first time with the two values, not only the first divergence");
  cmd->add_flag("--json", o->json, "Print JSON for tools instead of text");
  cmd->footer("Exit codes: 0 identical, 1 different, 2 bad input.");
  return Command{cmd, [o] { return diff(*o); }};
}

const CommandRegistration kDiffCommand{80, add_diff_command};

}  // namespace arcmas::cli
