// arcmas collect DIR: a sweep directory's runs merged into runs.csv and
// summarized per group in summary.csv, summary.md and report.html (with
// --by, in files of their own beside these: see report/collect.hpp).
#include <memory>
#include <sstream>
#include <string>

#include <fmt/format.h>

#include "cli.hpp"
#include "base/errors.hpp"
#include "report/collect.hpp"

namespace arcmas::cli {

namespace {

struct CollectOptions {
  std::string dir;
  std::string by;
};

ExitCode collect_dir(const CollectOptions& o) {
  CollectRequest req;
  req.dir = o.dir;
  std::stringstream keys(o.by);
  for (std::string k; std::getline(keys, k, ',');)
    if (!k.empty()) req.by.push_back(k);
  return run_reporting_errors([&] {
    const CollectOutcome r = collect(req);
    fmt::print("{} runs, {} complete, {} groups\n", r.runs, r.complete, r.groups);
    for (const auto& f : r.written) fmt::print("{}\n", f.string());
    return kComplete;
  });
}

}  // namespace

Command add_collect_command(CLI::App& app) {
  auto o = std::make_shared<CollectOptions>();
  auto* cmd = app.add_subcommand("collect",
                                 "Merge a sweep directory's runs into runs.csv, summary.csv, summary.md and report.html");
  cmd->add_option("dir", o->dir, "Sweep directory (holds campaign.json)")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--by", o->by,
                  "Group by these keys, comma-separated: scenario, architecture, seed, grid axes "
                  "(default: scenario, architecture and every grid axis); writes runs-by-KEYS.csv, "
                  "summary-by-KEYS.csv, summary-by-KEYS.md and report-by-KEYS.html beside the plain files, "
                  "KEYS joined by '-'");
  return Command{cmd, [o] { return collect_dir(*o); }};
}

const CommandRegistration kCollectCommand{60, add_collect_command};

}  // namespace arcmas::cli
