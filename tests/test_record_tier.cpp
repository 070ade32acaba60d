// The record tier on an assembled run (case_iib with the PI agents): the
// metrics see every sample from t = 0, the trajectory gets its header from
// the tier and a row every record_period, each row the columns of that
// instant and the winners and conditioning stages per MV.
#include <catch2/catch.hpp>

#include "sim/record_tier.hpp"
#include "sim/tier_list.hpp"
#include "tier_fixture.hpp"

using namespace arcmas;
using namespace arcmas::test;

namespace {
constexpr SimTime s(double seconds) { return static_cast<SimTime>(seconds * 1e6); }
}  // namespace

TEST_CASE("record tier: rows every record_period with the instant's columns, the metrics at every sample") {
  AssembledRun run("case_iib", "arc_mas", {"record_period=6 s"});
  Assembly& a = *run.assembly;
  KeepingRecorder rec;
  auto tier = make_record_tier(TierSetting{a, run.state, &rec, nullptr});
  // The header: the columns, then per MV its winner and its conditioning stage.
  REQUIRE(rec.header.size() == a.columns.names.size() + 4);
  CHECK(rec.header[0] == "t");
  CHECK(rec.header[a.columns.names.size()] == "u1_winner");
  CHECK(rec.header[a.columns.names.size() + 2] == "u1_conditioned");
  CHECK(rec.n_labels == 4);
  CHECK(rec.elements == a.elements);

  EventQueue q;
  tier->schedule(q, 0, s(-10), s(20));
  const std::size_t c = 0, winner = 1;
  for (int k = 0; k <= 6; ++k) {  // t = 0, 2, ..., 12 s
    run.state.x[c] = 1000.0 + 100.0 * k;
    run.state.signals[c] = 990.0 + 100.0 * k;
    run.state.winners = {static_cast<int32_t>(winner), -1};
    run.state.conditioned = {-1, static_cast<int32_t>(k)};
    CHECK(handle_instant(q, *tier) == s(2 * k));
  }
  // Rows at 0, 6 and 12 s, nothing in the warm-up.
  REQUIRE(rec.rows.size() == 3);
  const std::size_t col_c = 1, col_c_meas = a.columns.measured;
  for (std::size_t r = 0; r < 3; ++r) {
    INFO("row " << r);
    CHECK(rec.rows[r][0] == 6.0 * static_cast<double>(r));
    CHECK(rec.rows[r][col_c] == 1000.0 + 300.0 * static_cast<double>(r));
    CHECK(rec.rows[r][col_c_meas] == 990.0 + 300.0 * static_cast<double>(r));
    CHECK(rec.row_labels[r] == std::vector<int32_t>{1, -1, -1, static_cast<int32_t>(3 * r)});
  }
  CHECK(a.columns.names[col_c] == "C");
  CHECK(a.columns.names[col_c_meas] == "C_meas");
  // The metrics saw all seven samples: the largest C and 6 s above 1050 ppm.
  const auto m = a.metrics->values();
  CHECK(m.at("C_max").get<double>() == 1600.0);
  CHECK(m.at("C_max_meas").get<double>() == 1590.0);
  CHECK(m.at("hours_C_above_1050").get<double>() == Approx(12.0 / 3600));  // 1100 ... 1600: six samples of 2 s
}

TEST_CASE("record tier: without a recorder only the metrics are fed") {
  AssembledRun run("case_iib", "arc_mas");
  auto tier = make_record_tier(TierSetting{*run.assembly, run.state, nullptr, nullptr});
  EventQueue q;
  tier->schedule(q, 0, 0, s(10));
  run.state.x[0] = 2222.0;
  handle_instant(q, *tier);
  CHECK(q.next_time() == s(2));  // the sample grid only
  CHECK(run.assembly->metrics->values().at("C_max").get<double>() == 2222.0);
}
