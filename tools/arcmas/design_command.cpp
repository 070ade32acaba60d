// arcmas design: the paper's recipe on any plant. The steps are its
// subcommands, each in its own design_*_command.cpp, registered under
// "design" (CommandRegistration's parent).
#include <memory>
#include <vector>

#include "cli.hpp"

namespace arcmas::cli {

namespace {

Command add_design_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("design", "The paper's design recipe on any plant: analyse, tune, simc, check, generate");
  cmd->require_subcommand(1);
  auto steps = std::make_shared<std::vector<Command>>(add_registered_commands(*cmd, "design"));
  return Command{cmd, [steps]() -> ExitCode {
                   for (const Command& step : *steps)
                     if (*step.app) return step.run();
                   return kBadInput;  // require_subcommand(1) makes this unreachable
                 }};
}

}  // namespace

const CommandRegistration kDesignCommand{95, add_design_command};

}  // namespace arcmas::cli
