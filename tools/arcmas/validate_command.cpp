// arcmas validate FILE...: check scenario, architecture, run or campaign
// files without running anything: a scenario and an architecture together
// get every check `run` makes before the first sample, a campaign every
// check `sweep` makes before its first run, any other file alone every check
// that needs only that file. An error is the line `run` (or `sweep`) prints.
#include <memory>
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

ExitCode validate(const std::vector<std::string>& files) {
  if (files.size() == 2 && has_top_key(files[0], "scenario") && !has_top_key(files[0], "architecture") &&
      has_top_key(files[1], "architecture") && !has_top_key(files[1], "scenario")) {
    try {
      (void)validate_run(files[0], files[1]);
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
      validate_file(f);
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
  auto files = std::make_shared<std::vector<std::string>>();
  auto* cmd = app.add_subcommand(
      "validate",
      "Check YAML files as run would, without running: a scenario and an architecture given together as one run, "
      "a campaign as sweep would, any other file alone");
  cmd->add_option("files", *files, "Scenario, architecture, merged run or campaign files")
      ->required()
      ->check(CLI::ExistingFile);
  return Command{cmd, [files] { return validate(*files); }};
}

const CommandRegistration kValidateCommand{20, add_validate_command};

}  // namespace arcmas::cli
