// Every solver method, and a tight-tolerance reference, on Case IIB with
// Architecture A: every trajectory point within 0.05 ppm and 0.005 K. The
// fixed-step methods control no error, so this is what shows the barn's
// step is small enough.
#include <catch2/catch.hpp>

#include <fmt/format.h>

#include "test_support.hpp"

using namespace arcmas::test;

namespace {

struct Trajectory {
  std::vector<double> t, C, T;
};

Trajectory run_solver(const TempDir& tmp, const std::string& name, const std::string& solver_args) {
  const auto out = tmp.path() / name;
  auto r = run_cli(fmt::format("run {} {} --out {} -q {}", scenario("case_iib").string(), scenario("arc").string(),
                               out.string(), solver_args));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  auto rows = read_csv(out / "trajectory.csv");
  const auto& h = rows.at(0);
  auto col = [&](const char* c) { return static_cast<std::size_t>(std::find(h.begin(), h.end(), c) - h.begin()); };
  Trajectory tr;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    tr.t.push_back(std::stod(rows[i][col("t")]));
    tr.C.push_back(std::stod(rows[i][col("C")]));
    tr.T.push_back(std::stod(rows[i][col("T")]));
  }
  return tr;
}

}  // namespace

TEST_CASE("Every solver method agrees with a tight-tolerance run on Case IIB") {
  TempDir tmp("e2e-solvers");
  const auto tight =
      run_solver(tmp, "tight", "--set solver.method=arkode_erk --set solver.rtol=1e-10 --set solver.atol=1e-12");
  REQUIRE(tight.t.size() == 37000);
  for (const char* solver : {"arkode_erk", "cvode_bdf", "rk4", "arkode_erk_fixed"}) {
    INFO("solver " << solver);
    const auto tr = run_solver(tmp, solver, fmt::format("--set solver.method={}", solver));
    REQUIRE(tr.t == tight.t);
    double worst_C = 0, worst_T = 0;
    for (std::size_t i = 0; i < tr.t.size(); ++i) {
      worst_C = std::max(worst_C, std::fabs(tr.C[i] - tight.C[i]));
      worst_T = std::max(worst_T, std::fabs(tr.T[i] - tight.T[i]));
    }
    WARN(solver << ": largest deviation from the tight run: " << worst_C << " ppm, " << worst_T << " K");
    CHECK(worst_C <= 0.05);
    CHECK(worst_T <= 0.005);
  }
}
