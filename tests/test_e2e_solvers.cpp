// Every solver method, and a tight-tolerance reference, on Case IIB with
// Architecture A: every trajectory point within 0.05 ppm and 0.005 K. The
// fixed-step methods control no error, so this is what shows the barn's
// step is small enough.
#include <catch2/catch.hpp>

#include <algorithm>
#include <sstream>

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

namespace {

// The "largest |dev|" column of check-solver's line for @p state.
double deviation(const std::string& output, const std::string& state) {
  std::istringstream lines(output);
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string name;
    double dev = -1;
    if (words >> name && name == state && words >> dev) return dev;
  }
  FAIL("no line for " << state << " in:\n"
                      << output);
  return -1;
}

}  // namespace

TEST_CASE("check-solver measures the barn's rk4 against the tight reference") {
  const std::string files = scenario("case_iib").string() + " " + scenario("arc").string();
  auto one = run_cli("check-solver " + files);
  INFO(one.output);
  REQUIRE(one.exit_code == 0);
  CHECK(one.output.find("solver     rk4, step 2 s: 4.00 RHS/sample") != std::string::npos);
  const double c1 = deviation(one.output, "C"), t1 = deviation(one.output, "T");
  // Inside the bound by orders of magnitude, and not zero: rk4 is not the reference.
  CHECK(c1 > 0);
  CHECK(c1 <= 0.05 / 1000);
  CHECK(t1 > 0);
  CHECK(t1 <= 0.005 / 1000);
  for (const char* lag : {"u1_act", "u2_act"}) CHECK(deviation(one.output, lag) > 0);

  // Two steps a sample: a fourth-order error shrinks by about 2^4.
  auto two = run_cli("check-solver " + files + " --set solver.substeps=2");
  INFO(two.output);
  REQUIRE(two.exit_code == 0);
  CHECK(two.output.find("rk4, step 1 s: 8.00 RHS/sample") != std::string::npos);
  CHECK(deviation(two.output, "C") < c1 / 8);
  CHECK(deviation(two.output, "T") < t1 / 8);
}

TEST_CASE("A fixed step that does not divide the sample period is a located error") {
  TempDir tmp("e2e-solver-step");
  std::string text = read_file(scenario("case_iib"));
  const std::string method = "  method: rk4";
  const auto at = text.find(method);
  REQUIRE(at != std::string::npos);
  const auto eol = text.find('\n', at);
  text.insert(eol + 1, "  step: 3 s\n");
  const auto line = 1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(eol + 1), '\n');
  const auto file = tmp.path() / "case_iib.yaml";
  write_file(file, text);
  auto r = run_cli("run " + file.string() + " " + scenario("arc").string() + " --out " + (tmp.path() / "run").string());
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK(r.output.find(fmt::format("{}:{}:3: solver.step: 3 s does not divide the sample period (2 s)", file.string(),
                                  line)) != std::string::npos);
  CHECK(!std::filesystem::exists(tmp.path() / "run"));

  auto adaptive = run_cli("run " + scenario("case_iib").string() + " " + scenario("arc").string() +
                          " --set solver.method=cvode_bdf --set solver.substeps=2 --out " +
                          (tmp.path() / "run2").string());
  INFO(adaptive.output);
  CHECK(adaptive.exit_code == 2);
  CHECK(adaptive.output.find("solver.substeps: only the fixed-step methods") != std::string::npos);
}
