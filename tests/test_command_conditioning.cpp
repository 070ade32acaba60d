// The host's conditioning of a controller's commands: clip, then the move
// limit against the value applied at the previous step (sdk::MoveLimit, the
// same arithmetic as the selector chain's rate_limit stage).
#include <catch2/catch.hpp>

#include "arcmas/toolkit/move_limit.hpp"
#include "base/errors.hpp"
#include "sim/command_conditioning.hpp"

using arcmas::CommandConditioning;
using arcmas::MvConditioning;

namespace {

constexpr int32_t kClip = 5, kRate = 6;

MvConditioning spec(const std::string& mv, std::optional<std::pair<double, double>> clip, std::optional<double> rate) {
  return MvConditioning{mv, clip, rate, "/controller/conditioning/" + mv};
}

}  // namespace

TEST_CASE("sdk::MoveLimit: at most rate x period per step, either way, and says when it acted") {
  const arcmas::sdk::MoveLimit m(10, 2);  // 10 per minute at 2 s: 1/3 per step
  CHECK(m.max_move() == Approx(1.0 / 3));
  double v = 5;
  CHECK(m.apply(4.9, v) == false);
  CHECK(v == 5);
  v = 9;
  CHECK(m.apply(4, v));
  CHECK(v == Approx(4 + 1.0 / 3));
  v = -9;
  CHECK(m.apply(4, v));
  CHECK(v == Approx(4 - 1.0 / 3));
  CHECK_THROWS(arcmas::sdk::MoveLimit(0, 2));
  CHECK_THROWS(arcmas::sdk::MoveLimit(10, 0));
}

TEST_CASE("command conditioning: clip first, then the move limit from the last applied value") {
  arcmas::Document doc;
  CommandConditioning c(doc, {spec("u2", std::make_pair(0.0, 100.0), 30.0), spec("u1", std::make_pair(10.0, 20.0), std::nullopt)},
                        {"u1", "u2"}, {50.0, 0.0}, 2.0, kClip, kRate);
  CHECK(c.uses_clip());
  CHECK(c.uses_rate_limit());
  double mv[2] = {50, 120};
  int32_t cond[2] = {-1, -1};
  c.apply(mv, cond);
  CHECK(mv[0] == 20);  // clipped, no limit on u1
  CHECK(cond[0] == kClip);
  CHECK(mv[1] == Approx(1.0));  // clipped to 100, then 1 %/step up from 0
  CHECK(cond[1] == kRate);
  double next[2] = {15, 1.5};
  int32_t cond2[2] = {-1, -1};
  c.apply(next, cond2);
  CHECK(next[0] == 15);
  CHECK(next[1] == 1.5);  // within the limit of the last applied value (1)
  CHECK(cond2[0] == -1);
  CHECK(cond2[1] == -1);
  // A copy starts from the same t = 0 state (the tier runs a copy of the assembly's).
  CommandConditioning fresh(doc, {spec("u2", std::nullopt, 30.0)}, {"u1", "u2"}, {50.0, 0.0}, 2.0, kClip, kRate);
  CommandConditioning copy = fresh;
  double a[2] = {0, 50}, b[2] = {0, 50};
  int32_t ca[2] = {-1, -1}, cb[2] = {-1, -1};
  fresh.apply(a, ca);
  copy.apply(b, cb);
  CHECK(a[1] == b[1]);
}

TEST_CASE("command conditioning: an MV the plant does not have is a located error") {
  arcmas::Document doc;
  CHECK_THROWS_AS(CommandConditioning(doc, {spec("u9", std::nullopt, 3.0)}, {"u1", "u2"}, {0.0, 0.0}, 2.0, kClip, kRate),
                  arcmas::ConfigError);
}
