// arcmas design check: lint an architecture's selector chain against the
// plant of a scenario (design/chain_check.hpp). Findings go to stdout, one
// located line each; bad input is one "error:" line on stderr.
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "config/run_config.hpp"
#include "design/chain_check.hpp"
#include "design/chain_model.hpp"
#include "design/chain_facts.hpp"
#include "design/generate.hpp"
#include "plugin/plugin_loader.hpp"
#include "sim/assembly.hpp"

namespace arcmas::cli {

namespace {

struct CheckOptions {
  std::string scenario;
  std::string architecture;
  std::string spec;  ///< a design spec whose constraints give the agents' priorities; "" for none
  bool json{false};
};

nlohmann::json finding_json(const SourceMap& map, const design::Finding& f) {
  nlohmann::json j = {{"severity", design::severity_name(f.severity)},
                      {"rule", f.rule},
                      {"key", pointer_to_key(f.pointer)},
                      {"message", f.message}};
  if (const auto at = map.find(f.pointer)) {
    j["file"] = at->file;
    j["line"] = at->line;
    j["column"] = at->column;
  }
  return j;
}

ExitCode check(const CheckOptions& o) {
  Document doc;
  std::vector<design::Finding> findings;
  try {
    doc = build_run_document(o.scenario, o.architecture, {}, std::nullopt);
    const RunConfig config = read_run_config(doc);
    PluginLoader loader;
    // Every check a run makes before its first sample, except that the
    // final clips are judged here, as findings, rather than refused.
    const Assembly assembly(doc, config, loader, ConfigPart::run, nullptr, FinalClipPolicy::record);
    design::ChainFacts facts = design::read_chain_facts(assembly, doc);
    if (!o.spec.empty()) {
      // The spec's priority where the agent declares none; where both say
      // one and they differ, the agent's stands and a warning says so.
      for (const auto& [name, text] : design::spec_priorities(o.spec))
        for (auto& a : facts.agents) {
          if (a.name != name) continue;
          const design::Priority p = design::parse_priority(text);
          if (a.priority == design::Priority::none) {
            a.priority = p;
          } else if (a.priority != p) {
            findings.push_back({design::Severity::warning, "spec-priority", a.pointer,
                                fmt::format("'{}' declares priority {}, the spec {} gives it {}", a.name,
                                            design::priority_name(a.priority), o.spec, text)});
          }
        }
    }
    std::string why;
    const auto model = facts.has_network ? design::chain_model(o.scenario, facts, why) : std::nullopt;
    auto checked = design::check_chain(facts, model ? &*model : nullptr, why);
    findings.insert(findings.end(), checked.begin(), checked.end());
  } catch (const ConfigError& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return kBadInput;
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {} + {}: {}\n", o.scenario, o.architecture, e.what());
    return kBadInput;
  }
  std::size_t counts[3] = {0, 0, 0};
  for (const auto& f : findings) ++counts[static_cast<int>(f.severity)];
  if (o.json) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& f : findings) list.push_back(finding_json(doc.map, f));
    const nlohmann::json out = {{"scenario", o.scenario},
                                {"architecture", o.architecture},
                                {"findings", list},
                                {"errors", counts[0]},
                                {"warnings", counts[1]},
                                {"notes", counts[2]}};
    fmt::print("{}\n", out.dump(2));
  } else {
    for (const auto& f : findings) fmt::print("{}\n", design::finding_line(doc.map, f));
    fmt::print("{} + {}: {} error{}, {} warning{}, {} note{}\n", o.scenario, o.architecture, counts[0],
               counts[0] == 1 ? "" : "s", counts[1], counts[1] == 1 ? "" : "s", counts[2], counts[2] == 1 ? "" : "s");
  }
  return counts[0] ? kCheckFailed : kComplete;
}

Command add_design_check_command(CLI::App& design) {
  auto o = std::make_shared<CheckOptions>();
  auto* cmd = design.add_subcommand(
      "check", "Lint an architecture's selector chain against a scenario's plant: clips, selector directions, "
               "priorities, unreachable elements, unused agents");
  cmd->add_option("scenario", o->scenario, "Scenario file (its plant)")->required();
  cmd->add_option("architecture", o->architecture, "Architecture file (its agents and orchestrator)")->required();
  cmd->add_option("--spec", o->spec,
                  "Design spec (schemas/design.schema.json) whose constraints give the agents of the same name "
                  "their priority where they declare none")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--json", o->json, "Print the findings as JSON for tools instead of text");
  cmd->footer(
      "Each finding is one line, ARCH.yaml:line:col: severity: rule: message, with a severity of error, warning "
      "or note; the rules and their criteria are in docs/design.md. The rules that need the plant's linear model "
      "(gain-sign, mv-moves-cv, rate-vs-tau) take it at the scenario's initial state, without actuator lags. "
      "Exit codes: 0 no error "
      "(warnings and notes printed), 1 at least one finding is an error (the class of a run that failed), "
      "2 bad input.");
  return Command{cmd, [o] { return check(*o); }};
}

}  // namespace

const CommandRegistration kDesignCheckCommand{40, add_design_check_command, "design"};

}  // namespace arcmas::cli
