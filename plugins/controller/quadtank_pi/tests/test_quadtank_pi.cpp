// The quadruple tank's hard-coded controller: its elements, its arithmetic
// against PiBlocks and the MIN/clip written out, and its parameter errors.
#include <catch2/catch.hpp>

#include <array>
#include <vector>

#include "quadtank_pi.hpp"

using arcmas::plugins::PiBlock;
using arcmas::plugins::QuadtankPi;
using nlohmann::json;
namespace sdk = arcmas::sdk;

namespace {

const std::vector<std::string> kSignals{"h1", "h2", "h3", "h4", "sp_h1", "sp_h2", "h_upper_max"};
enum { H1,
       H2,
       H3,
       H4,
       SP1,
       SP2,
       LIM,
       N_SIGNALS };

json context() {
  return {{"name", "quadtank_pi"},
          {"signals", kSignals},
          {"period_s", 1.0},
          {"sample_period_s", 1.0},
          {"seed", 1},
          {"agents", json::array()},
          {"mvs", {"v1", "v2"}},
          {"mv_info", {{"v1", {{"unit", "V"}, {"min", 0.0}, {"max", 10.0}}}, {"v2", {{"unit", "V"}, {"min", 0.0}, {"max", 10.0}}}}},
          {"initial_mv", {{"v1", 3.15}, {"v2", 3.15}}}};
}

// The P+ pairing: v1 holds h2, v2 holds h1; v1 feeds tank 4, v2 tank 3.
json params() {
  return json::parse(R"({
    "v1": {"loop": {"name": "level_2", "cv": "h2", "sp": "sp_h2", "Kc": 0.316, "Ti": 124.6},
           "guard": {"name": "guard_4", "cv": "h4", "sp": "h_upper_max", "Kc": 1.0, "Ti": 40}},
    "v2": {"loop": {"name": "level_1", "cv": "h1", "sp": "sp_h1", "Kc": 0.268, "Ti": 85.1},
           "guard": {"name": "guard_3", "cv": "h3", "sp": "h_upper_max", "Kc": 1.0, "Ti": 40}}})");
}

QuadtankPi make(const json& p = params()) {
  sdk::Host host(nullptr);
  return QuadtankPi(sdk::Params(p), sdk::Context(context()), host);
}

std::string error_key(const json& p) {
  try {
    make(p);
  } catch (const sdk::ParamError& e) {
    return e.key() + ": " + e.what();
  }
  return "(accepted)";
}

}  // namespace

TEST_CASE("quadtank_pi: describe names the blocks pump by pump, then the clip") {
  const auto d = make().describe();
  CHECK(d["elements"] == json{"level_2", "guard_4", "level_1", "guard_3", "clip"});
  CHECK(d["conditioning"] == json{"clip"});
}

TEST_CASE("quadtank_pi: steps equal PiBlocks with the MIN and the clip written out") {
  auto c = make();
  PiBlock l2(0.316, 124.6, 124.6, 1.0, 3.15), g4(1.0, 40, 40, 1.0, 3.15);
  PiBlock l1(0.268, 85.1, 85.1, 1.0, 3.15), g3(1.0, 40, 40, 1.0, 3.15);
  // Levels: h3 first below its limit, then above it (the guard takes v2),
  // then h1 far below its setpoint with the limit raised (v2's loop
  // wins again and its request beyond 10 V is clipped).
  const std::vector<std::array<double, N_SIGNALS>> samples{
      {12.4, 13.2, 4.7, 5.0, 14.0, 13.2, 15.0},
      {12.5, 13.1, 15.4, 5.1, 14.0, 13.2, 15.0},
      {2.0, 13.0, 4.0, 5.1, 60.0, 13.2, 50.0}};
  const std::vector<std::array<int, 2>> winners{{0, 2}, {0, 3}, {0, 2}};
  const std::vector<std::array<int, 2>> clips{{-1, -1}, {-1, -1}, {-1, 4}};
  for (std::size_t n = 0; n < samples.size(); ++n) {
    INFO("sample " << n);
    const auto& s = samples[n];
    double mv[2];
    int32_t winner[2], conditioned[2];
    sdk::ArbitrationInput in{};
    in.signals = s.data();
    in.n_signals = s.size();
    sdk::ArbitrationOutput out{};
    out.mv = mv;
    out.winner = winner;
    out.conditioned = conditioned;
    out.n_mv = 2;
    c.step(in, out);
    auto chain = [](PiBlock& loop, PiBlock& guard, double sp, double y, double lim, double yg) {
      double u = loop.propose(sp, y);
      const double g = guard.propose(lim, yg);
      if (g < u) u = g;
      u = u < 0.0 ? 0.0 : (u > 10.0 ? 10.0 : u);
      loop.applied(u);
      guard.applied(u);
      return u;
    };
    const double v1 = chain(l2, g4, s[SP2], s[H2], s[LIM], s[H4]);
    const double v2 = chain(l1, g3, s[SP1], s[H1], s[LIM], s[H3]);
    CHECK(mv[0] == v1);
    CHECK(mv[1] == v2);
    CHECK(winner[0] == winners[n][0]);
    CHECK(winner[1] == winners[n][1]);
    CHECK(conditioned[0] == clips[n][0]);
    CHECK(conditioned[1] == clips[n][1]);
    CHECK(c.block(1, QuadtankPi::kLoop).integrator() == l1.integrator());
    CHECK(c.block(1, QuadtankPi::kGuard).integrator() == g3.integrator());
  }
  CHECK(c.record()["winner"] == json{{"v1", "level_2"}, {"v2", "level_1"}});
}

TEST_CASE("quadtank_pi: parameter errors name their key") {
  auto p = params();
  p["v2"]["guard"]["name"] = "level_2";
  CHECK_THAT(error_key(p), Catch::StartsWith("v2.guard.name: 'level_2' names another block already"));
  p = params();
  p["v1"]["loop"]["cv"] = "h5";
  CHECK_THAT(error_key(p), Catch::StartsWith("v1.loop.cv: unknown signal 'h5'"));
  p = params();
  p["v1"]["guard"]["Ti"] = 0;
  CHECK_THAT(error_key(p), Catch::StartsWith("v1.guard.Ti: must be > 0 s"));
}
