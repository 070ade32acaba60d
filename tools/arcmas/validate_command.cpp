// arcmas validate FILE...: check scenario, architecture, run or campaign
// files without running anything: a scenario and an architecture together
// get every check `run` makes before the first sample, a campaign every
// check `sweep` makes before its first run, any other file alone every check
// that needs only that file (an architecture's agents and orchestrator are
// created as run creates them, without a plant). An error is the line `run`
// (or `sweep`) prints.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cli.hpp"
#include "base/errors.hpp"
#include "campaign/campaign.hpp"
#include "campaign/sweep.hpp"

namespace arcmas::cli {

namespace {

// Which top-level key a file has decides whether a pair of files is a
// scenario and an architecture to be checked together.
bool has_top_key(const std::string& file, const char* key) {
  try {
    const Document doc = load_yaml_file(file);
    return doc.json.is_object() && doc.json.contains(key);
  } catch (const std::exception&) {
    return false;
  }
}

struct ValidateOptions {
  std::vector<std::string> files;
  std::vector<std::string> overrides;
  std::uint64_t seed{0};
  CLI::Option* seed_option{nullptr};
};

ExitCode validate(const ValidateOptions& o) {
  const auto& files = o.files;
  const bool pair = files.size() == 2 && has_top_key(files[0], "scenario") && !has_top_key(files[0], "architecture") &&
                    has_top_key(files[1], "architecture") && !has_top_key(files[1], "scenario");
  const bool overridden = !o.overrides.empty() || *o.seed_option;
  if (overridden && !pair && !(files.size() == 1 && !has_top_key(files[0], "scenarios"))) {
    fmt::print(stderr,
               "error: validate: --set and --seed apply to one run: give a scenario and an architecture, or one "
               "scenario, architecture or run file (a campaign's overrides are in its YAML)\n");
    return kBadInput;
  }
  std::optional<std::uint64_t> seed;
  if (*o.seed_option) seed = o.seed;
  if (pair) {
    try {
      (void)validate_run(files[0], files[1], o.overrides, seed);
      fmt::print("{} + {}: ok\n", files[0], files[1]);
      return kComplete;
    } catch (const ConfigError& e) {
      fmt::print(stderr, "error: {}\n", e.what());
    } catch (const std::exception& e) {
      fmt::print(stderr, "error: {} + {}: {}\n", files[0], files[1], e.what());
    }
    return kBadInput;
  }
  int bad = 0;
  for (const auto& f : files) {
    try {
      if (has_top_key(f, "scenarios") && has_top_key(f, "architectures")) {
        // A campaign: checked as sweep checks it before its first run.
        std::size_t combinations = 0;
        const Campaign c = checked_campaign(f, &combinations);
        fmt::print(
            "{}: ok (a campaign of {} runs; its {} combinations of scenario, architecture and grid point "
            "checked as run would)\n",
            f, c.runs.size(), combinations);
        continue;
      }
      validate_file(f, o.overrides, seed);
      fmt::print("{}: ok\n", f);
    } catch (const ConfigError& e) {
      // The line `run` prints for the same error (it already names the file).
      fmt::print(stderr, "error: {}\n", e.what());
      ++bad;
    } catch (const std::exception& e) {
      fmt::print(stderr, "error: {}: {}\n", f, e.what());
      ++bad;
    }
  }
  return bad ? kBadInput : kComplete;
}

}  // namespace

Command add_validate_command(CLI::App& app) {
  auto o = std::make_shared<ValidateOptions>();
  auto* cmd = app.add_subcommand(
      "validate",
      "Check YAML files as run would, without running: a scenario and an architecture given together as one run, "
      "a campaign as sweep would, any other file alone");
  cmd->add_option("files", o->files, "Scenario, architecture, merged run or campaign files")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--set", o->overrides,
                  "Override a key as run would, e.g. --set agents.tc_5.params.pb=2 (repeatable; one run's files only)")
      ->take_last()
      ->allow_extra_args(false)
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  o->seed_option = cmd->add_option("--seed", o->seed, "Check with this seed, as run --seed would");
  return Command{cmd, [o] { return validate(*o); }};
}

const CommandRegistration kValidateCommand{20, add_validate_command};

}  // namespace arcmas::cli
