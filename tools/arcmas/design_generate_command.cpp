// arcmas design generate: architectures (the validation swap, Rule-MAS and
// B) from a design spec (design/generate.hpp).
#include <filesystem>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "cli.hpp"
#include "design/generate.hpp"

namespace arcmas::cli {

namespace {

struct GenerateOptions {
  std::filesystem::path spec, out;
  bool force{false};
};

ExitCode generate(const GenerateOptions& o) {
  return run_reporting_errors([&] {
    const design::Generation g = design::generate_architectures(o.spec);
    design::write_generation(g, o.out, o.force);
    for (const auto& w : g.warnings) fmt::print(stderr, "{}\n", w);
    fmt::print("{}", g.summary);
    for (const auto& f : g.files)
      if (f.name.find('/') == std::string::npos) fmt::print(stderr, "wrote {}\n", (o.out / f.name).string());
    return kComplete;
  });
}

Command add_design_generate_command(CLI::App& design) {
  auto o = std::make_shared<GenerateOptions>();
  auto* cmd = design.add_subcommand(
      "generate", "Write the validation swap, Rule-MAS and B architectures from a design spec (SIMC-tuned, chained by "
                  "constraint direction, gain sign and priority)");
  cmd->add_option("spec", o->spec, "Design spec YAML (schemas/design.schema.json)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out,-o", o->out, "Directory the architectures are written into")->required();
  cmd->add_flag("--force", o->force, "Replace architectures generated earlier in --out (never other files)");
  cmd->footer(
      "Writes validation_swap.yaml, rule_mas.yaml, llm_mas_b.yaml and prompts/. A lower limit whose MV raises its CV "
      "gets a MAX stage, one whose MV lowers it a MIN stage (an upper limit the other way round); stages go "
      "economics, comfort, safety (the last wins), then the clip to the plant's range. Exit codes: 0 done, 2 bad "
      "spec or a plant that gives no tuning at the spec's point (a singular G(0), a step that never settles).");
  return Command{cmd, [o] { return generate(*o); }};
}

}  // namespace

const CommandRegistration kDesignGenerateCommand{35, add_design_generate_command, "design"};

}  // namespace arcmas::cli
