#include "campaign/slurm_script.hpp"

#include <fmt/format.h>

namespace arcmas {

std::string shell_quote(const std::string& s) {
  const bool plain = !s.empty() && s.find_first_not_of(
                                       "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                       "0123456789-_./=:,+@%") == std::string::npos;
  if (plain) return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

namespace {

std::string sweep_words(const SlurmOptions& o, const std::string& k) {
  return fmt::format("{} -q sweep {} --out {} --jobs {} --shard {}/{}", shell_quote(o.executable.string()),
                     shell_quote(o.campaign.string()), shell_quote(o.out.string()), o.jobs_per_task, k, o.tasks);
}

}  // namespace

std::string slurm_script(const SlurmOptions& o) {
  std::string s = "#!/bin/bash\n";
  s += fmt::format("# Campaign '{}' as a Slurm array of {} tasks: task K runs slice K of the plan.\n", o.name,
                   o.tasks);
  s += "# Submit with `sbatch` on this file; a resubmission skips the runs that are complete.\n";
  s += fmt::format("# Afterwards: {} collect {}\n", shell_quote(o.executable.string()), shell_quote(o.out.string()));
  s += fmt::format("#SBATCH --job-name={}\n", o.name);
  s += fmt::format("#SBATCH --array=1-{}{}\n", o.tasks, o.array_max > 0 ? fmt::format("%{}", o.array_max) : "");
  s += "#SBATCH --ntasks=1\n";
  s += fmt::format("#SBATCH --cpus-per-task={}\n", o.jobs_per_task);
  s += fmt::format("#SBATCH --output={}\n", (o.out / "slurm" / "task-%a.out").string());
  if (!o.partition.empty()) s += fmt::format("#SBATCH --partition={}\n", o.partition);
  if (!o.time.empty()) s += fmt::format("#SBATCH --time={}\n", o.time);
  s += "set -eu\n";
  s += fmt::format("exec {}\n", sweep_words(o, "\"$SLURM_ARRAY_TASK_ID\""));
  return s;
}

std::string parallel_line(const SlurmOptions& o) {
  return fmt::format("seq 1 {} | parallel --jobs {} {}\n", o.tasks, "\"$(nproc)\"", sweep_words(o, "{}"));
}

}  // namespace arcmas
