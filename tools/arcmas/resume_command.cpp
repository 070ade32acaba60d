// arcmas resume RUN_DIR: finish a killed or interrupted run (see run/resume.hpp).
#include <memory>
#include <string>

#include <fmt/format.h>

#include "cli.hpp"
#include "run/resume.hpp"

namespace arcmas::cli {

namespace {

struct ResumeOptions {
  std::string run_dir;
};

ExitCode resume(const ResumeOptions& o) {
  const ResumeOutcome r = resume_run(o.run_dir, true);
  if (r.status != RunStatus::complete) {
    fmt::print(stderr, "error: {}\n", r.error);
    if (r.refused)
      fmt::print(stderr, "run directory (unchanged, still resumable): {}\n", o.run_dir);
    else if (r.status == RunStatus::failed)
      fmt::print(stderr, "run directory (failed): {}\n", o.run_dir);
    return exit_code(r.status);
  }
  fmt::print("resumed and complete: {}\n", o.run_dir);
  return kComplete;
}

}  // namespace

Command add_resume_command(CLI::App& app) {
  auto o = std::make_shared<ResumeOptions>();
  auto* cmd = app.add_subcommand("resume", "Finish a killed run (manifest 'running') or one stopped by a signal ('interrupted') by deterministic re-execution");
  cmd->add_option("run_dir", o->run_dir, "Run directory of the killed or interrupted run")->required()->check(CLI::ExistingDirectory);
  cmd->footer("Exit codes: 0 complete, 1 refused (the first difference is named; nothing changed) or failed, 2 bad input.");
  return Command{cmd, [o] { return resume(*o); }};
}

const CommandRegistration kResumeCommand{90, add_resume_command};

}  // namespace arcmas::cli
