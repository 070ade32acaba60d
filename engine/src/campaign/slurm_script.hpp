// The Slurm array job (and the GNU parallel line) that run a campaign as
// N slices: task K runs `arcmas sweep CAMPAIGN --out DIR --shard K/N`.
// Each slice skips what is complete, so a resubmitted array finishes the
// rest, and `arcmas collect DIR` merges the results afterwards.
#pragma once

#include <filesystem>
#include <string>

namespace arcmas {

struct SlurmOptions {
  std::filesystem::path executable;  // the arcmas binary, absolute
  std::filesystem::path campaign;    // absolute
  std::filesystem::path out;         // absolute
  std::size_t tasks{1};              // N: array tasks = slices
  unsigned jobs_per_task{1};         // --jobs inside a task (and --cpus-per-task)
  std::string partition;             // empty: the cluster's default
  std::string time;                  // empty: the partition's default, e.g. "01:00:00"
  std::size_t array_max{0};          // 0: no limit; else at most this many tasks at once
  std::string name;                  // the job name
};

/** ConfigError, naming the option, when a path of @p o cannot be written
 *  into the scripts safely: a control character (a newline would end the
 *  line it is on and start a command), or a backslash in the output
 *  directory (sbatch would then expand no %a in #SBATCH --output). */
void check_script_paths(const SlurmOptions& o);

/** sweep.sbatch's text (check_script_paths first). */
std::string slurm_script(const SlurmOptions& o);

/** The same slices with GNU parallel on one machine, as one shell line
 *  (check_script_paths first). The paths reach parallel's command through
 *  the environment, never as words of it. */
std::string parallel_line(const SlurmOptions& o);

/** @p s quoted for a POSIX shell when it needs it ('...', with ' as '\''). */
std::string shell_quote(const std::string& s);

/** @p s as one value of an #SBATCH line, which sbatch splits itself (not a
 *  shell): "...", with \ before ", \ and #, when it needs it. */
std::string sbatch_quote(const std::string& s);

/** @p s with every % doubled: literal text in an sbatch filename pattern. */
std::string sbatch_pattern_literal(const std::string& s);

}  // namespace arcmas
