// The record tier on an assembled run (case_iib with the PI agents): the
// metrics see every sample from t = 0, the trajectory gets its header from
// the tier and a row every record_period, each row the columns of that
// instant and the winners and conditioning stages per MV.
#include <catch2/catch.hpp>

#include <algorithm>

#include "sim/record_tier.hpp"
#include "sim/tier_list.hpp"
#include "hand_built.hpp"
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

// The same tier on sources built by hand: the hand-built plant of the
// sample tier's test (C and T; u1 with a lag, u2 without; four
// disturbances), one schedule, and two metrics, with no scenario.
namespace {

struct HandBuiltRecord {
  explicit HandBuiltRecord(Recorder* rec)
      : plant({nlohmann::json(-5), nlohmann::json(80), nlohmann::json(0.001), nlohmann::json(300)}) {
    columns.names = {"t", "C", "T", "C_meas", "T_meas", "u1", "u2", "u1_act", "d0", "d1", "d2", "d3", "sp"};
    columns.states = 1;
    columns.measured = 3;
    columns.commands = 5;
    columns.lagged = 7;
    columns.lagged_inputs = {0};
    columns.disturbances = 8;
    columns.schedules = 12;
    MetricConfig c_max;
    c_max.name = "C_max_meas";
    c_max.kind = "max";
    c_max.signal = "C";
    c_max.measured = true;
    c_max.given = {"signal", "on"};
    MetricConfig lag_min = c_max;
    lag_min.name = "u1_act_min";
    lag_min.kind = "min";
    lag_min.signal = "u1_act";
    lag_min.measured = false;
    lag_min.given = {"signal"};
    MetricResolver r;
    r.signal = [this](const std::string& name, bool measured, const std::string&) {
      const std::string column = measured ? name + "_meas" : name;
      return static_cast<std::size_t>(std::find(columns.names.begin(), columns.names.end(), column) -
                                      columns.names.begin());
    };
    metrics = std::make_unique<MetricSet>(std::vector<MetricConfig>{c_max, lag_min}, r, 2);
    RecordSources in;
    in.sample_period = s(2);
    in.record_period = s(4);
    in.columns = &columns;
    in.system = plant.system.get();
    in.n_states = 2;
    in.n_disturbances = 4;
    in.n_schedules = 1;
    in.first_disturbance = 2;
    in.first_schedule = 6;
    in.mvs = {"u1", "u2"};
    in.elements = {"a", "b", "clip"};
    in.metrics = metrics.get();
    state.x = {1000.0, 10.0, 45.0};
    state.signals = {1001.0, 10.5, -5.0, 80.0, 0.001, 300.0, 900.0};
    state.winners = {0, 1};
    state.conditioned = {-1, 2};
    state.modes = {-1, -1};
    tier = std::make_unique<RecordTier>(std::move(in), state, rec);
  }
  HandBuiltPlant plant;
  ColumnLayout columns;
  std::unique_ptr<MetricSet> metrics;
  RunState state;
  std::unique_ptr<RecordTier> tier;
};

}  // namespace

TEST_CASE("record tier, hand-built: each column from its source, a row every record_period, metrics every sample") {
  KeepingRecorder rec;
  HandBuiltRecord x(&rec);
  REQUIRE(rec.header.size() == 13 + 4);
  CHECK(rec.header[13] == "u1_winner");
  CHECK(rec.header[16] == "u2_conditioned");
  CHECK(rec.elements == std::vector<std::string>{"a", "b", "clip"});
  EventQueue q;
  x.tier->schedule(q, 0, s(-4), s(10));
  for (int k = 0; k < 5; ++k) {  // 0, 2, 4, 6, 8 s: the warm-up is not recorded
    x.state.signals[0] = 1001.0 + 10.0 * k;
    x.state.x[2] = 45.0 - k;
    CHECK(handle_instant(q, *x.tier) == s(2 * k));
  }
  REQUIRE(rec.rows.size() == 3);  // 0, 4 and 8 s
  const std::vector<double> first{0, 1000, 10, 1001, 10.5, 50, 0, 45, -5, 80, 0.001, 300, 900};
  CHECK(rec.rows[0] == first);
  CHECK(rec.rows[2][0] == 8.0);
  CHECK(rec.rows[2][3] == 1041.0);  // C_meas: the signal
  CHECK(rec.rows[2][7] == 41.0);    // u1_act: the lag's state
  CHECK(rec.row_labels[1] == std::vector<int32_t>{0, 1, -1, 2});
  const auto m = x.metrics->values();
  CHECK(m.at("C_max_meas") == 1041.0);
  CHECK(m.at("u1_act_min") == 41.0);
}

TEST_CASE("record tier, hand-built: without a recorder only the metrics' events are scheduled") {
  HandBuiltRecord x(nullptr);
  EventQueue q;
  x.tier->schedule(q, 0, 0, s(10));
  CHECK(event_times(q, s(7)) == std::vector<SimTime>{0, s(2), s(4), s(6)});
}
