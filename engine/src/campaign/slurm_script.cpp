#include "campaign/slurm_script.hpp"

#include <fmt/format.h>

#include "base/errors.hpp"

namespace arcmas {

namespace {

constexpr const char* kPlainWord =
    "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_./=:,+@%";

/** @p s on one line: a control byte written as \xNN, a C1 control
 *  character (U+0080 to U+009F, which some readers take for a line break)
 *  as \uNNNN. */
std::string shown(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    const auto next = i + 1 < s.size() ? static_cast<unsigned char>(s[i + 1]) : 0;
    if (c < 0x20 || c == 0x7f) {
      out += fmt::format("\\x{:02x}", c);
    } else if (c == 0xc2 && next >= 0x80 && next <= 0x9f) {
      out += fmt::format("\\u{:04x}", next);
      ++i;
    } else {
      out += static_cast<char>(c);
    }
  }
  return out;
}

/** The first control character of @p s (a C0 byte, DEL, or a C1 code
 *  point in UTF-8), as "a newline (\x0a)", or "" when there is none. */
std::string control_character(const std::string& s) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c == '\n') return "a newline (\\x0a)";
    if (c == '\r') return "a carriage return (\\x0d)";
    if (c < 0x20 || c == 0x7f) return fmt::format("the control character \\x{:02x}", c);
    if (c == 0xc2 && i + 1 < s.size()) {
      const auto d = static_cast<unsigned char>(s[i + 1]);
      if (d >= 0x80 && d <= 0x9f) return fmt::format("the control character U+{:04X}", d);
    }
  }
  return "";
}

void check_path(const std::string& key, const std::string& path) {
  const std::string bad = control_character(path);
  if (!bad.empty())
    throw ConfigError(fmt::format("{}: '{}' holds {}; a path written into slurm/sweep.sbatch and slurm/parallel.sh "
                                  "may hold no control character",
                                  key, shown(path), bad));
}

std::string sweep_words(const SlurmOptions& o, const std::string& k) {
  return fmt::format("{} -q sweep {} --out {} --jobs {} --shard {}/{}", shell_quote(o.executable.string()),
                     shell_quote(o.campaign.string()), shell_quote(o.out.string()), o.jobs_per_task, k, o.tasks);
}

}  // namespace

std::string shell_quote(const std::string& s) {
  const bool plain = !s.empty() && s.find_first_not_of(kPlainWord) == std::string::npos;
  if (plain) return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string sbatch_quote(const std::string& s) {
  const bool plain = !s.empty() && s.find_first_not_of(kPlainWord) == std::string::npos;
  if (plain) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\' || c == '#') q += '\\';
    q += c;
  }
  return q + "\"";
}

std::string sbatch_pattern_literal(const std::string& s) {
  std::string out;
  for (char c : s) out += c == '%' ? std::string("%%") : std::string(1, c);
  return out;
}

void check_script_paths(const SlurmOptions& o) {
  check_path("the arcmas executable", o.executable.string());
  check_path("campaign", o.campaign.string());
  check_path("--out", o.out.string());
  // sbatch reads a backslash anywhere in a filename pattern as "expand no
  // replacement symbol": every task would write one task-%a.out.
  if (o.out.string().find('\\') != std::string::npos)
    throw ConfigError(fmt::format("--out: '{}' holds a backslash, which keeps Slurm from expanding %a in "
                                  "#SBATCH --output (each array task's log); choose a directory without one",
                                  o.out.string()));
}

std::string slurm_script(const SlurmOptions& o) {
  check_script_paths(o);
  std::string s = "#!/bin/bash\n";
  s += fmt::format("# Campaign '{}' as a Slurm array of {} tasks: task K runs slice K of the plan.\n", o.name,
                   o.tasks);
  s += "# Submit with `sbatch` on this file; a resubmission skips the runs that are complete.\n";
  s += fmt::format("# Afterwards: {} collect {}\n", shell_quote(o.executable.string()), shell_quote(o.out.string()));
  // sbatch reads the #SBATCH lines itself, not through a shell: a value is
  // one word, "..." groups and a backslash takes the next character as it
  // is (sbatch_quote); in --output, %% is a literal %.
  s += fmt::format("#SBATCH --job-name={}\n", sbatch_quote(o.name));
  s += fmt::format("#SBATCH --array=1-{}{}\n", o.tasks, o.array_max > 0 ? fmt::format("%{}", o.array_max) : "");
  s += "#SBATCH --ntasks=1\n";
  s += fmt::format("#SBATCH --cpus-per-task={}\n", o.jobs_per_task);
  s += fmt::format("#SBATCH --output={}\n",
                   sbatch_quote(sbatch_pattern_literal((o.out / "slurm").string()) + "/task-%a.out"));
  if (!o.partition.empty()) s += fmt::format("#SBATCH --partition={}\n", sbatch_quote(o.partition));
  if (!o.time.empty()) s += fmt::format("#SBATCH --time={}\n", sbatch_quote(o.time));
  s += "set -eu\n";
  s += fmt::format("exec {}\n", sweep_words(o, "\"$SLURM_ARRAY_TASK_ID\""));
  return s;
}

std::string parallel_line(const SlurmOptions& o) {
  check_script_paths(o);
  // GNU parallel joins its command's words and hands them to a shell again,
  // and replaces {}, {.}, {= ... =} and the like inside them: a path quoted
  // once for this shell would be read a second time. So the paths travel in
  // the environment, and parallel's command is a fixed text that names them.
  return fmt::format(
      "seq 1 {} | arcmas_bin={} arcmas_campaign={} arcmas_out={} parallel --jobs \"$(nproc)\" "
      "'\"$arcmas_bin\" -q sweep \"$arcmas_campaign\" --out \"$arcmas_out\" --jobs {} --shard {{}}/{}'\n",
      o.tasks, shell_quote(o.executable.string()), shell_quote(o.campaign.string()), shell_quote(o.out.string()),
      o.jobs_per_task, o.tasks);
}

}  // namespace arcmas
