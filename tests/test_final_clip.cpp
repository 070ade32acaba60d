// The final clip of an MV's network (sim/final_clip.hpp), the one verdict
// run, validate and design check act on.
#include <catch2/catch.hpp>

#include <vector>

#include <nlohmann/json.hpp>

#include "sim/final_clip.hpp"

using arcmas::FinalClip;
using arcmas::final_clip_of;
using arcmas::InputInfo;
using nlohmann::json;
using Catch::Matchers::Contains;

namespace {

InputInfo fan(bool range_given = true) {
  InputInfo in;
  in.signal.name = "u1";
  in.signal.unit = "%";
  in.min = 0;
  in.max = 100;
  in.range_given = range_given;
  return in;
}

json chain(const std::vector<json>& tail) {
  json stages = json::array({{{"stage", 0}, {"selector", "init"}, {"members", {"u0"}}},
                             {{"stage", 1}, {"selector", "max"}, {"members", {"cc_1000"}}}});
  for (const auto& s : tail) stages.push_back(s);
  return stages;
}

json clip(int k, double lo, double hi) { return {{"stage", k}, {"selector", "clip"}, {"members", json::array()}, {"lo", lo}, {"hi", hi}}; }

}  // namespace

TEST_CASE("final clip: within, outside, missing and undescribed", "[final_clip]") {
  auto c = final_clip_of(chain({clip(2, 0, 100)}), "u1", fan());
  CHECK(c.verdict == FinalClip::Verdict::within);
  CHECK(c.stage == 2);
  CHECK(c.clip == std::make_pair(0.0, 100.0));
  CHECK(c.message.empty());

  c = final_clip_of(chain({clip(2, 0, 120)}), "u1", fan());
  CHECK(c.verdict == FinalClip::Verdict::outside);
  CHECK(c.message == "the final clip of 'u1' is [0, 120], outside the plant's range 0 to 100 %");
  // Without a declared range nothing is outside it.
  CHECK(final_clip_of(chain({clip(2, 0, 120)}), "u1", fan(false)).verdict == FinalClip::Verdict::within);

  c = final_clip_of(chain({}), "u1", fan());
  CHECK(c.verdict == FinalClip::Verdict::missing);
  CHECK(c.stage == -1);
  CHECK_THAT(c.message, Contains("the network of MV 'u1' ends with no clip; the host clips its commands to the "
                                 "plant's range 0 to 100 % and counts them (mv_outside_range_u1)"));
  CHECK_THAT(final_clip_of(chain({}), "u1", fan(false)).message, Contains("declares no range for it either"));

  c = final_clip_of(chain({{{"stage", 2}, {"selector", "clip"}, {"members", json::array()}}}), "u1", fan());
  CHECK(c.verdict == FinalClip::Verdict::undescribed);
}

TEST_CASE("final clip: a clip before a selecting stage is not final, a rate limit after it may follow", "[final_clip]") {
  // clip, then a MIN stage: the MIN's request reaches the MV unclipped.
  json stages = chain({clip(2, 0, 100), {{"stage", 3}, {"selector", "min"}, {"members", {"tc_0"}}}});
  CHECK(final_clip_of(stages, "u1", fan()).verdict == FinalClip::Verdict::missing);
  // clip, then a rate limit: still the final clip.
  stages = chain({clip(2, 10, 90), {{"stage", 3}, {"selector", "rate_limit"}, {"members", json::array()}}});
  const auto c = final_clip_of(stages, "u1", fan());
  CHECK(c.verdict == FinalClip::Verdict::within);
  CHECK(c.stage == 2);
  // Two clips: the last one counts.
  CHECK(final_clip_of(chain({clip(2, 0, 100), clip(3, -5, 100)}), "u1", fan()).verdict ==
        FinalClip::Verdict::outside);
}
