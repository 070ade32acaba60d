// arcmas design simc: SIMC PI settings for a first-order-plus-dead-time
// model the user already has (design/simc.hpp).
#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "design/simc.hpp"
#include "design_options.hpp"

namespace arcmas::cli {

namespace {

struct SimcOptions {
  design::Fopdt model;
  std::string rule{"paper"};
  bool json{false};
};

ExitCode simc(const SimcOptions& o) {
  design::PiSettings pi;
  design::TauCRule rule;
  try {
    rule = design::TauCRule::parse(o.rule);
    pi = design::simc(o.model, rule);
  } catch (const std::invalid_argument& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return kBadInput;
  }
  if (o.json) {
    const nlohmann::json out = {{"model", {{"Kp", o.model.Kp}, {"tau_s", o.model.tau}, {"theta_s", o.model.theta}}},
                                {"rule", rule.text()},
                                {"tau_c_s", pi.tau_c},
                                {"Kc", pi.Kc},
                                {"Ti_s", pi.Ti}};
    fmt::print("{}\n", out.dump(2));
  } else {
    fmt::print("model: Kp {:g}, tau {:g} s, theta {:g} s\nrule: {} (tau_c {:g} s)\nKc {:.6g}  (MV unit per CV unit)\nTi {:.6g} s\n",
               o.model.Kp, o.model.tau, o.model.theta, rule.text(), pi.tau_c, pi.Kc, pi.Ti);
  }
  return kComplete;
}

Command add_design_simc_command(CLI::App& design) {
  auto o = std::make_shared<SimcOptions>();
  auto* cmd = design.add_subcommand("simc", "SIMC PI settings (Kc, Ti) for a first-order-plus-dead-time model");
  cmd->add_option("--Kp", o->model.Kp, "Steady-state gain, CV unit per MV unit (its sign is the loop's)")->required();
  cmd->add_option("--tau", o->model.tau, "Time constant [s]")->required();
  cmd->add_option("--theta", o->model.theta, "Dead time [s] (an actuator lag counts as one; default 0)");
  add_tau_c_option(cmd, o->rule);
  cmd->add_flag("--json", o->json, "Print JSON for tools instead of text");
  cmd->footer("Kc = tau / (Kp (tau_c + theta)), Ti = min(tau, 4 (tau_c + theta)). Exit codes: 0 done, 2 bad input.");
  return Command{cmd, [o] { return simc(*o); }};
}

}  // namespace

const CommandRegistration kDesignSimcCommand{10, add_design_simc_command, "design"};

}  // namespace arcmas::cli
