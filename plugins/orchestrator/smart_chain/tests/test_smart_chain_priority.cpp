// Priority is never reordered: a property test. Random proposal sets,
// measured values and parameters (updates inside and outside the bounds)
// drive smart_chain and an independent model written from the rules in
// README.md; every stage of every arbitration is checked against it.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>

#include "smart_chain_fixture.hpp"

using namespace smart_test;

namespace {

constexpr double kPeriod = 2.0, kFullScale = 100.0, kMaxBias = 25.0, kMargin = 10.0;
constexpr std::size_t kIntervals = 30;  // 60 s window

// The rules of README.md, written out for the fixture's network.
struct Model {
  double dwell{0}, k_T{0}, k_C{0}, band{0}, d_T{0}, d_C{0};  // deadbands [unit/s]
  std::vector<double> T_hist, C_hist;
  struct Hold {
    std::string holder;
    double won_at{0};
  };
  std::map<int, Hold> holds;  // per u1 stage

  struct TrendAgent {
    std::string name;
    bool on_T;
    bool lower;
    int sp_signal;  // -1: the constant 3000
    double band;
    double sign;
  };
  const std::vector<TrendAgent> trend{{"tc_5", true, true, kSpTc5, 1, -1},
                                      {"cc_1000", false, false, kSpCc1000, 100, 1},
                                      {"tc_20", true, false, kSpTc20, 1, 1},
                                      {"tc_0", true, true, kSpTc0, 1, -1},
                                      {"cc_3000", false, false, -1, 300, 1}};

  static double slope(const std::vector<double>& h) {
    if (h.size() < kIntervals + 1) return 0.0;
    const std::size_t n = kIntervals + 1, first = h.size() - n;
    const double xm = (n - 1) / 2.0;
    double ym = 0;
    for (std::size_t i = 0; i < n; ++i) ym += h[first + i];
    ym /= n;
    double sxy = 0, sxx = 0;
    for (std::size_t i = 0; i < n; ++i) {
      sxy += (i - xm) * (h[first + i] - ym);
      sxx += (i - xm) * (i - xm);
    }
    return sxy / sxx / kPeriod;
  }

  std::map<std::string, double> biases(const std::vector<double>& sig) {
    T_hist.push_back(sig[kT]);
    C_hist.push_back(sig[kC]);
    const double rT = slope(T_hist), rC = slope(C_hist);
    std::map<std::string, double> b;
    for (const auto& a : trend) {
      const double k = a.on_T ? k_T : k_C, r = a.on_T ? rT : rC, y = a.on_T ? sig[kT] : sig[kC];
      const double excess = std::fabs(r) - (a.on_T ? d_T : d_C);
      const double sp = a.sp_signal < 0 ? 3000.0 : sig[a.sp_signal];
      const bool near = a.lower ? y <= sp + a.band : y >= sp - a.band;
      const bool toward = a.lower ? r < 0 : r > 0;
      double x = 0;
      if (k > 0 && near && toward && excess > 0) x = a.sign * std::min(k * excess * kFullScale / a.band, kMaxBias);
      if (sig[kT] < 3.0 && x > 0) x = 0;  // the guard: every trend agent drives u1
      b[a.name] = x;
    }
    return b;
  }

  // One u1 stage: returns {value, winner}.
  std::pair<double, std::string> stage(int k, bool is_min, const std::vector<std::string>& members,
                                       const std::map<std::string, double>& p, double x,
                                       const std::string& x_el, double t) {
    const double dir = is_min ? -1 : 1;
    std::pair<double, std::string> raw{x, x_el};
    for (const auto& m : members)
      if ((p.at(m) - raw.first) * dir > 0) raw = {p.at(m), m};
    const bool raw_binds = raw.first != x;
    auto it = holds.find(k);
    if (it != holds.end() && raw.second != it->second.holder && t - it->second.won_at < dwell) {
      const double held = p.at(it->second.holder);
      const bool binds = (held - x) * dir > 0;
      const bool in_band = !raw_binds && (x - held) * dir < band;
      const bool takeover = raw_binds && (raw.first - held) * dir > kMargin;
      if ((binds || in_band) && !takeover) return {held, it->second.holder};
    }
    if (raw_binds) holds[k] = {raw.second, t};
    return raw;
  }
};

}  // namespace

TEST_CASE("smart_chain: priority is never reordered (random proposals, measurements, parameters)") {
  std::mt19937_64 rng(20260512);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto uniform = [&](double a, double b) { return a + (b - a) * unit(rng); };
  long holds_seen = 0, biases_seen = 0, guarded_seen = 0, rejected = 0, accepted = 0;

  for (int episode = 0; episode < 60; ++episode) {
    Model model;
    // YAML starting values: 0 (off) or inside the bounds.
    model.dwell = unit(rng) < 0.3 ? 0.0 : std::round(uniform(0, 600));
    model.k_T = unit(rng) < 0.3 ? 0.0 : uniform(0, 500);
    model.k_C = unit(rng) < 0.3 ? 0.0 : uniform(0, 500);
    model.band = unit(rng) < 0.5 ? 0.0 : uniform(0, 8);
    json params = smart_params(model.dwell, model.k_T, model.k_C, model.band);
    if (unit(rng) < 0.5) {
      const double dT = uniform(0, 0.05), dC = uniform(0, 5);  // [unit/min]
      params["trend"]["gains"]["T"]["deadband_per_min"] = dT;
      params["trend"]["gains"]["C"]["deadband_per_min"] = dC;
      model.d_T = dT / 60.0, model.d_C = dC / 60.0;
    }
    auto sc = make(params);
    const json described = sc.describe();

    double T = uniform(-4, 24), C = uniform(600, 3400);
    std::map<std::string, double> p;
    for (const auto& [n, mv] : kAgents) p[n] = uniform(-10, 110);
    for (int i = 0; i < 400; ++i) {
      const double t = kPeriod * i;
      // Supervisor updates now and then: half of them out of bounds or malformed.
      if (i % 37 == 0 && i > 0) {
        json update = json::object();
        bool bad = false;
        const double r = unit(rng);
        if (r < 0.15)
          update["dwell_s"] = uniform(-100, 9.99), bad = true;
        else if (r < 0.25)
          update["k_trend_T"] = uniform(500.01, 2000), bad = true;
        else if (r < 0.3)
          update["memory"] = 1, bad = true;
        else if (r < 0.35)
          update["k_trend_C"] = "high", bad = true;
        else if (r < 0.4)
          update["dwell_s"] = std::numeric_limits<double>::infinity(), bad = true;
        if (unit(rng) < 0.7) update["dwell_s"] = bad && update.contains("dwell_s") ? update["dwell_s"] : json(uniform(10, 600));
        if (unit(rng) < 0.7) update["k_trend_T"] = bad && update.contains("k_trend_T") ? update["k_trend_T"] : json(uniform(0, 500));
        if (unit(rng) < 0.7) update["k_trend_C"] = bad && update.contains("k_trend_C") ? update["k_trend_C"] : json(uniform(0, 500));
        const json before = sc.tunables();
        bool threw = false;
        try {
          sc.set_tunables(update);
        } catch (const sdk::TunableError&) {
          threw = true;
        }
        REQUIRE(threw == bad);
        if (bad) {
          ++rejected;
          REQUIRE(sc.tunables() == before);
        } else {
          ++accepted;
          if (update.contains("dwell_s")) model.dwell = update["dwell_s"].get<double>();
          if (update.contains("k_trend_T")) model.k_T = update["k_trend_T"].get<double>();
          if (update.contains("k_trend_C")) model.k_C = update["k_trend_C"].get<double>();
        }
        REQUIRE(sc.describe() == described);  // no tunable touches the network
      }
      // Measurements: random walks with ramps and jumps; proposals persist
      // or jump, sometimes onto a few shared values (ties).
      T += uniform(-0.08, 0.06) + (unit(rng) < 0.01 ? uniform(-3, 3) : 0.0);
      C += uniform(-6, 8) + (unit(rng) < 0.01 ? uniform(-300, 300) : 0.0);
      T = std::clamp(T, -5.0, 25.0), C = std::clamp(C, 500.0, 3500.0);
      for (auto& [n, v] : p) {
        const double r = unit(rng);
        if (r < 0.05)
          v = uniform(-10, 110);
        else if (r < 0.08)
          v = std::vector<double>{40, 50, 60}[rng() % 3];
        else
          v += uniform(-1, 1);
      }
      const double u0 = unit(rng) < 0.9 ? 50.0 : uniform(0, 100);
      const auto sig = signals(C, T, u0);
      const Result r = step(sc, t, p, sig);

      // The model's adjusted proposals and bias bounds.
      const auto b = model.biases(sig);
      std::map<std::string, double> adj = p;
      for (const auto& [n, x] : b) {
        const double got = sc.trend().bias()[agent_index(n)];
        REQUIRE(got == Approx(x).margin(1e-9));
        REQUIRE(std::fabs(got) <= kMaxBias);
        if (T < 3.0) REQUIRE(got <= 0.0);  // the guard: no push raises u1
        if (sc.trend().guarded()[agent_index(n)]) ++guarded_seen;
        if (got != 0.0) ++biases_seen;
        adj[n] = sc.adjusted()[agent_index(n)];
        REQUIRE(adj[n] == Approx(p[n] + x).margin(1e-9));
      }

      // Stage by stage on u1.
      const auto& values = sc.network().values(0);
      const auto& winners = sc.network().winners(0);
      const auto& el = sc.elements();
      struct S {
        int k;
        bool is_min;
        std::vector<std::string> members;
      };
      const std::vector<S> stages{{1, true, {"tc_5"}}, {2, false, {"cc_1000", "tc_20"}}, {3, true, {"tc_0"}}, {4, false, {"cc_3000"}}};
      double x = u0;
      std::string x_el = "u0";
      REQUIRE(values[0] == u0);
      for (const auto& s : stages) {
        const double in = values[s.k - 1], out = values[s.k];
        const std::string w = el[winners[s.k]];
        // The output is the input or a member's adjusted proposal, on the
        // stage's side of the input or at most the hold band short of it.
        bool is_member = false;
        for (const auto& m : s.members) is_member |= (w == m && out == adj[m]);
        REQUIRE((out == in || is_member));
        const double dir = s.is_min ? -1.0 : 1.0;
        REQUIRE((out - in) * dir > -std::max(model.band, 0.0) - 1e-12);
        if (model.band == 0.0) REQUIRE((out - in) * dir >= 0.0);
        // If any member binds, a binding member wins: a later stage always
        // overrides what the earlier ones passed on.
        bool any_binds = false;
        for (const auto& m : s.members) any_binds |= (adj[m] - in) * dir > 0;
        if (any_binds) REQUIRE((out - in) * dir > 0);
        if (!any_binds && out != in) REQUIRE(model.band > 0.0);
        // The winner is what the documented rules imply.
        const auto expected = model.stage(s.k, s.is_min, s.members, adj, x, x_el, t);
        REQUIRE(out == Approx(expected.first).margin(1e-9));
        REQUIRE(w == expected.second);
        x = expected.first, x_el = expected.second;
      }
      REQUIRE(r.u1 == std::clamp(values[4], 0.0, 100.0));
      REQUIRE(r.w1 == x_el);
      REQUIRE(r.u2 == std::clamp(p["tc_heater"], 0.0, 100.0));
      holds_seen += static_cast<long>(sc.dwell_rule().holds().size());
    }
  }
  // The draws exercised every behaviour.
  INFO("holds " << holds_seen << ", biases " << biases_seen << ", guarded " << guarded_seen << ", rejected "
                << rejected << ", accepted " << accepted);
  CHECK(holds_seen > 100);
  CHECK(biases_seen > 100);
  CHECK(guarded_seen > 10);
  CHECK(rejected > 20);
  CHECK(accepted > 20);
}
