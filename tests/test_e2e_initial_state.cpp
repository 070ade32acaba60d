// Initial state: the plant's steady state under the t = 0 inputs unless the
// scenario gives one; an optional noise-free warm-up before t = 0.
#include <catch2/catch.hpp>

#include <fmt/format.h>

#include "test_support.hpp"

using namespace arcmas::test;

namespace {

std::vector<std::vector<std::string>> run_rows(const TempDir& tmp, const std::string& name, const std::string& sets) {
  const auto out = tmp.path() / name;
  auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=600 {}", scenario("case_iib").string(),
                               scenario("arc").string(), out.string(), sets));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return read_csv(out / "trajectory.csv");
}

double cell(const std::vector<std::vector<std::string>>& rows, std::size_t row, const char* col) {
  const auto& h = rows[0];
  return std::stod(rows[row][static_cast<std::size_t>(std::find(h.begin(), h.end(), col) - h.begin())]);
}

}  // namespace

TEST_CASE("the default initial state is the steady state under the t = 0 inputs") {
  TempDir tmp("init-steady");
  auto rows = run_rows(tmp, "steady", "");
  // Case IIB at u1 = u0 = 50 %, u2 = 0, T_out = 0, 80 cows: Q = 0.1 + 14.9 * 0.5.
  const double Q = 0.1 + 14.9 * 0.5;
  CHECK(cell(rows, 1, "C") == Approx(420 + 80 * 5e-5 * 1e6 / Q).epsilon(1e-12));
  CHECK(cell(rows, 1, "T") == Approx(80 * 1000 / (1.2 * 1005 * Q + 2000)).epsilon(1e-12));
  CHECK(cell(rows, 1, "u1_act") == 50);
  CHECK(cell(rows, 1, "u2_act") == 0);
  // Nothing moves before the controllers see noise: the state after 2 s equals it.
  CHECK(cell(rows, 2, "C") == Approx(cell(rows, 1, "C")).epsilon(1e-9));
}

TEST_CASE("a given initial state is used as it is") {
  TempDir tmp("init-given");
  auto rows = run_rows(tmp, "given", "--set plant.initial.C=2000");
  CHECK(cell(rows, 1, "C") == 2000);
}

TEST_CASE("a warm-up runs the loop noise-free before t = 0") {
  TempDir tmp("init-warmup");
  auto cold = run_rows(tmp, "cold", "--set plant.initial.C=2000");
  auto warm = run_rows(tmp, "warm", "--set plant.initial.C=2000 --set warmup=4h");
  CHECK(cell(warm, 1, "t") == 0);
  CHECK(warm.size() == cold.size());
  // Four hours of closed loop bring C from 2000 ppm back near the nominal 950.
  CHECK(cell(warm, 1, "C") < 1010);
  CHECK(cell(warm, 1, "C") > 900);
}
