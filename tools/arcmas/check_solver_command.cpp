// arcmas check-solver SCENARIO ARCHITECTURE: run the scenario, then drive
// the plant with that run's MVs by its solver and by a tight-tolerance
// reference, and print the largest deviation of every state between the
// two (see run/solver_check.hpp).
#include <memory>
#include <string>

#include <fmt/format.h>

#include "cli.hpp"
#include "base/errors.hpp"
#include "run/solver_check.hpp"

namespace arcmas::cli {

namespace {

std::string describe(const SolverConfig& s) {
  if (s.method == "rk4") return fmt::format("rk4, step {} s", s.step_s);
  if (s.method == "arkode_erk_fixed")
    return fmt::format("arkode_erk_fixed, step {} s, {}", s.step_s,
                       s.tableau.empty() ? std::string("order-4 default table") : s.tableau);
  return fmt::format("{}, rtol {}, atol {}", s.method, s.rtol, s.atol);
}

ExitCode check(const SolverCheckRequest& request) {
  return run_reporting_errors([&] {
    const SolverCheck c = check_solver(request);
    const double n = c.samples > 0 ? static_cast<double>(c.samples) : 1.0;
    fmt::print("{} + {}: {} samples\n", request.scenario.string(), request.architecture.string(), c.samples);
    fmt::print("solver     {}: {:.2f} RHS/sample\n", describe(c.solver),
               static_cast<double>(c.solver_stats.rhs_evals) / n);
    fmt::print("reference  {}: {:.2f} RHS/sample\n", describe(c.reference),
               static_cast<double>(c.reference_stats.rhs_evals) / n);
    fmt::print("both driven by the run's MVs; the largest deviation over the samples from t = 0:\n\n");
    std::size_t width = 5;
    for (const auto& s : c.states) width = std::max(width, s.name.size());
    fmt::print("{:<{}}  {:>16}  {:>12}\n", "state", width, "largest |dev|", "at t [s]");
    for (const auto& s : c.states) fmt::print("{:<{}}  {:>16.3e}  {:>12}\n", s.name, width, s.largest, s.at_s);
    return kComplete;
  });
}

}  // namespace

Command add_check_solver_command(CLI::App& app) {
  auto q = std::make_shared<SolverCheckRequest>();
  auto* cmd = app.add_subcommand(
      "check-solver", "Compare a run's solver with a tight-tolerance reference: the largest deviation per state");
  cmd->add_option("scenario", q->scenario, "Scenario YAML")->required()->check(CLI::ExistingFile);
  cmd->add_option("architecture", q->architecture, "Architecture YAML")->required()->check(CLI::ExistingFile);
  cmd->add_option("--set", q->overrides,
                  "Override a key of the merged document, e.g. --set solver.method=rk4 (repeatable)")
      ->take_last()
      ->allow_extra_args(false)
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--reference-rtol", q->reference_rtol, "The reference's relative tolerance (arkode_erk)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--reference-atol", q->reference_atol, "The reference's absolute tolerance")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  return Command{cmd, [q] { return check(*q); }};
}

const CommandRegistration kCheckSolverCommand{100, add_check_solver_command};

}  // namespace arcmas::cli
