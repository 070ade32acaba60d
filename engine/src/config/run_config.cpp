#include "config/run_config.hpp"

#include <algorithm>
#include <map>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "arcmas/duration.hpp"
#include "base/errors.hpp"

namespace arcmas {

namespace {

enum class Sign { positive,
                  non_negative };

// Keys the run schema gives a default are present once fill_defaults() has
// run (build_run_document does that), so they are read without a fallback
// here: a default is written in the schema only. Keys whose absence means
// something else (no operator period, a value taken from another key) keep
// their fallback.
class Reader {
 public:
  explicit Reader(Document& doc) : doc_(doc) {}
  const Document& doc() const { return doc_; }

  [[noreturn]] void fail(const std::string& pointer, const std::string& message) const {
    throw ConfigError(locate(doc_.map, pointer, message));
  }
  const nlohmann::json* find(const std::string& pointer) const {
    nlohmann::json::json_pointer p(pointer);
    return doc_.json.contains(p) ? &doc_.json.at(p) : nullptr;
  }
  const nlohmann::json& require(const std::string& pointer) const {
    if (const auto* v = find(pointer)) return *v;
    const auto segments = pointer_segments(pointer);
    fail(pointer, "missing required key '" + (segments.empty() ? std::string() : segments.back()) + "'");
  }
  SimTime duration(const std::string& pointer, Sign sign = Sign::positive) const {
    return as_duration(pointer, require(pointer), sign);
  }
  SimTime duration(const std::string& pointer, SimTime fallback, Sign sign = Sign::positive) const {
    const auto* v = find(pointer);
    return v ? as_duration(pointer, *v, sign) : fallback;
  }
  double number(const std::string& pointer) const { return as_number(pointer, require(pointer)); }
  double number(const std::string& pointer, double fallback) const {
    const auto* v = find(pointer);
    return v ? as_number(pointer, *v) : fallback;
  }
  std::string string(const std::string& pointer) const { return as_string(pointer, require(pointer)); }
  std::string string(const std::string& pointer, const std::string& fallback) const {
    const auto* v = find(pointer);
    return v ? as_string(pointer, *v) : fallback;
  }
  /** A number, or a string holding a JSON pointer to a number elsewhere. */
  double number_or_reference(const std::string& pointer, double fallback) const {
    const auto* v = find(pointer);
    if (!v) return fallback;
    if (v->is_number()) return v->get<double>();
    if (v->is_string()) {
      const std::string target = v->get<std::string>();
      if (target.empty() || target[0] != '/')
        fail(pointer, "expected a number or a reference such as \"/plant/params/P_h\"");
      const auto* ref = find(target);
      if (!ref || !ref->is_number())
        fail(pointer, "'" + target + "' does not name a number in the run document");
      return ref->get<double>();
    }
    fail(pointer, "expected a number or a reference, got " + v->dump());
  }
  /** A period: a duration, or "sample" / "operator". */
  SimTime period(const std::string& pointer, SimTime sample, SimTime op, SimTime fallback) const {
    const auto* v = find(pointer);
    if (!v) return fallback;
    if (v->is_string() && v->get<std::string>() == "sample") return sample;
    if (v->is_string() && v->get<std::string>() == "operator") {
      if (op <= 0) fail(pointer, "'operator' needs the scenario to declare operator_period");
      return op;
    }
    return duration(pointer, fallback);
  }
  void ensure_object(const std::string& pointer, const std::string& parent) {
    nlohmann::json::json_pointer p(pointer);
    if (!doc_.json.contains(p)) {
      doc_.json[p] = nlohmann::json::object();
      if (auto where = doc_.map.find(parent)) doc_.map.set(pointer, *where);
    }
  }

 private:
  SimTime as_duration(const std::string& pointer, const nlohmann::json& v, Sign sign) const {
    const auto d = sdk::duration_value(v);
    if (!d) fail(pointer, v.is_string() || v.is_number() ? sdk::not_a_duration(v) : "expected a duration, got " + v.dump());
    const SimTime t = *d;
    if (sign == Sign::positive && t <= 0) fail(pointer, "must be > 0, got " + v.dump());
    if (sign == Sign::non_negative && t < 0) fail(pointer, "must not be negative, got " + v.dump());
    return t;
  }
  double as_number(const std::string& pointer, const nlohmann::json& v) const {
    if (!v.is_number()) fail(pointer, "expected a number, got " + v.dump());
    return v.get<double>();
  }
  std::string as_string(const std::string& pointer, const nlohmann::json& v) const {
    if (!v.is_string()) fail(pointer, "expected a string, got " + v.dump());
    return v.get<std::string>();
  }

  Document& doc_;
};

void read_outputs(const Reader& r, RunConfig& c) {
  const std::string level = r.string("/outputs/level", "full");
  c.outputs.level = level == "metrics"     ? OutputConfig::Level::metrics
                    : level == "decimated" ? OutputConfig::Level::decimated
                                           : OutputConfig::Level::full;
  if (c.outputs.level == OutputConfig::Level::decimated && c.record_period <= c.sample_period)
    r.fail(r.find("/record_period") ? "/record_period" : "/outputs/level",
           fmt::format("outputs.level decimated needs a record_period longer than the sample period ({} s)",
                       to_seconds(c.sample_period)));
  const auto compression = parse_compression(r.string("/outputs/compression", "none"));
  if (!compression) r.fail("/outputs/compression", "expected one of none, gzip, zstd");
  c.outputs.compression = *compression;
  if (const auto* level = r.find("/outputs/compression_level")) {
    const int lo = min_compression_level(c.outputs.compression), hi = max_compression_level(c.outputs.compression);
    if (c.outputs.compression == Compression::none)
      r.fail("/outputs/compression_level", "a compression level needs outputs.compression gzip or zstd");
    if (!level->is_number_integer() || level->get<long long>() < lo || level->get<long long>() > hi)
      r.fail("/outputs/compression_level", fmt::format("expected an integer from {} to {} for {}, got {}", lo, hi,
                                                       compression_name(c.outputs.compression), level->dump()));
    c.outputs.compression_level = level->get<int>();
  }
  if (const auto* digits = r.find("/outputs/significant_digits")) {
    if (!digits->is_number_integer() || digits->get<long long>() < 1 || digits->get<long long>() > 16)
      r.fail("/outputs/significant_digits", "expected an integer from 1 to 16, got " + digits->dump());
    c.outputs.significant_digits = digits->get<int>();
  }
  const std::string cassette = r.string("/outputs/cassette", "verbatim");
  c.outputs.dedup_cassette = cassette == "deduplicated";
  c.outputs.keep_cassette = cassette != "none";
  if (!c.outputs.keep_cassette && c.outputs.level != OutputConfig::Level::metrics)
    r.fail("/outputs/cassette",
           "cassette none is only for outputs.level metrics (the other levels keep what replay "
           "and resume need)");
}

// The scenario's periods are known (sample_period > 0) unless an
// architecture is read alone; then only what it says by itself is checked.
ElementConfig read_element(Reader& r, const std::string& at, const RunConfig& c, bool agent) {
  const bool scenario_known = c.sample_period > 0;
  ElementConfig e;
  e.pointer = at;
  e.plugin = r.string(at + "/plugin", "");
  e.name = agent ? r.string(at + "/name", "") : e.plugin;
  e.mv = agent ? r.string(at + "/mv", "") : "";
  if (!scenario_known) {
    if (const auto* v = r.find(at + "/period"); v && !(v->is_string() && (*v == "sample" || *v == "operator")))
      e.period = r.duration(at + "/period");  // else 0: the scenario's period
    e.log_period = r.duration(at + "/log_period", 0, Sign::non_negative);
    return e;
  }
  e.period = r.period(at + "/period", c.sample_period, c.operator_period, c.sample_period);
  if (e.period % c.sample_period != 0)
    r.fail(at + "/period", fmt::format("must be a multiple of the sample period ({} s)",
                                       to_seconds(c.sample_period)));
  e.log_period = r.duration(at + "/log_period", c.log_period, Sign::non_negative);
  r.ensure_object(at + "/params", at);
  return e;
}

void read_metrics(Reader& r, RunConfig& c) {
  if (const auto* metrics = r.find("/metrics")) {
    for (const auto& [name, spec] : metrics->items()) {
      MetricConfig m;
      const std::string at = child_pointer("/metrics", name);
      m.name = name;
      m.pointer = at;
      m.kind = r.string(at + "/kind", "");
      m.signal = r.string(at + "/signal", "");
      m.threshold = r.number(at + "/threshold");
      if (const auto* ref = r.find(at + "/ref"); ref && ref->is_string())
        m.ref_signal = r.string(at + "/ref");
      else
        m.ref = r.number(at + "/ref");
      // Which keys the entry holds and which an input wrote: the metric
      // registry (sim/metrics.cpp) refuses those its kind does not read.
      if (spec.is_object())
        for (const auto& [key, value] : spec.items()) {
          if (key == "kind") continue;
          m.given.push_back(key);
          if (r.doc().map.written(child_pointer(at, key))) m.written.push_back(key);
        }
      m.from = r.duration(at + "/from", 0, Sign::non_negative);
      if (r.find(at + "/to")) {
        m.to = r.duration(at + "/to", 0, Sign::non_negative);
        if (m.to <= m.from) r.fail(at + "/to", "must be after 'from'");
      }
      m.band = r.number(at + "/band", 0.02);
      if (!(m.band > 0 && m.band < 1)) r.fail(at + "/band", "must be a fraction of the step, between 0 and 1");
      m.tolerance = r.number(at + "/tolerance", 0);
      if (r.find(at + "/tolerance") && !(m.tolerance > 0)) r.fail(at + "/tolerance", "must be > 0");
      m.scale = r.number(at + "/scale");
      m.power = r.number_or_reference(at + "/power", 0);
      m.mv = r.string(at + "/mv", "");
      m.stage = r.string(at + "/stage", "");
      m.agent = r.string(at + "/agent", "");
      m.pb = r.number(at + "/pb", 0);
      m.constraint = r.string(at + "/constraint", "");
      m.period = r.duration(at + "/period", c.operator_period > 0 ? c.operator_period : c.sample_period);
      m.measured = r.string(at + "/on") == "measured";
      c.metrics.push_back(m);
    }
  }
}

// The compare table's columns; each must name one of the scenario's metrics,
// so a typo is found before anything runs, not as an empty column after.
void read_report(Reader& r, RunConfig& c) {
  const auto* report = r.find("/report");
  if (!report) return;
  std::vector<std::string> names;
  for (const auto& m : c.metrics) names.push_back(m.name);
  for (std::size_t i = 0; i < report->size(); ++i) {
    const std::string at = "/report/" + std::to_string(i);
    ReportColumn col;
    col.pointer = at;
    col.metric = r.string(at + "/metric");
    col.header = r.string(at + "/header", col.metric);
    col.format = r.string(at + "/format", col.format);
    if (std::find(names.begin(), names.end(), col.metric) == names.end())
      r.fail(at + "/metric", names.empty() ? fmt::format("unknown metric '{}'; the scenario declares no metrics", col.metric)
                                           : fmt::format("unknown metric '{}'; expected one of {}", col.metric, fmt::join(names, ", ")));
    c.report.push_back(col);
  }
}

/** Extra plugin folders, each relative to the YAML file that names it. */
void read_plugin_path(const Reader& r, RunConfig& c) {
  if (const auto* pp = r.find("/plugin_path"))
    for (std::size_t i = 0; i < pp->size(); ++i)
      c.plugin_path.push_back(
          resolve_relative(r.doc(), "/plugin_path/" + std::to_string(i), pp->at(i).get<std::string>()).string());
}

/** solver.step, solver.substeps and solver.tableau: the fixed-step methods'
 *  keys. Absent, the step is the sample period over substeps (1). */
void read_fixed_step(Reader& r, RunConfig& c) {
  const bool fixed = is_fixed_step_method(c.solver.method);
  const auto* step = r.find("/solver/step");
  const auto* substeps = r.find("/solver/substeps");
  const auto* tableau = r.find("/solver/tableau");
  if (!fixed) {
    for (const char* key : {"step", "substeps"})
      if (r.find(std::string("/solver/") + key))
        r.fail(std::string("/solver/") + key, "only the fixed-step methods (rk4, arkode_erk_fixed) take a step");
  }
  if (tableau && c.solver.method != "arkode_erk_fixed")
    r.fail("/solver/tableau", "only arkode_erk_fixed takes a Butcher table");
  if (!fixed) return;
  if (r.find("/solver/max_step")) r.fail("/solver/max_step", "a fixed-step method takes step or substeps, not max_step");
  SimTime h = c.sample_period;
  if (substeps) {
    if (!substeps->is_number_integer() || substeps->get<long long>() < 1)
      r.fail("/solver/substeps", "expected an integer >= 1, got " + substeps->dump());
    const long long n = substeps->get<long long>();
    if (c.sample_period % n != 0)
      r.fail("/solver/substeps", fmt::format("{} steps do not divide the sample period ({} s) into whole microseconds",
                                             n, to_seconds(c.sample_period)));
    h = c.sample_period / n;
  }
  if (step) {
    const SimTime given = r.duration("/solver/step");
    if (c.sample_period % given != 0)
      r.fail("/solver/step", fmt::format("{} s does not divide the sample period ({} s)", to_seconds(given),
                                         to_seconds(c.sample_period)));
    if (substeps && given != h)
      r.fail("/solver/step", fmt::format("{} s disagrees with substeps ({} steps of {} s a sample); give one of them",
                                         to_seconds(given), substeps->get<long long>(), to_seconds(h)));
    h = given;
  }
  c.solver.step_s = to_seconds(h);
  if (tableau) {
    c.solver.tableau = r.string("/solver/tableau");
    if (!erk_table_exists(c.solver.tableau))
      r.fail("/solver/tableau", "unknown ARKODE explicit table '" + c.solver.tableau +
                                    "' (for example ARKODE_ZONNEVELD_5_3_4 or ARKODE_DORMAND_PRINCE_7_4_5)");
  }
}

/** The keys a scenario holds. */
void read_scenario_part(Reader& r, RunConfig& c) {
  c.scenario = r.string("/scenario", "scenario");
  c.duration = r.duration("/duration");
  c.sample_period = r.duration("/sample_period");
  c.operator_period = r.duration("/operator_period", 0);
  if (c.operator_period > 0 && c.operator_period % c.sample_period != 0)
    r.fail("/operator_period", "must be a multiple of the sample period");
  c.record_period = r.duration("/record_period", c.sample_period);
  if (c.record_period % c.sample_period != 0)
    r.fail("/record_period", "must be a multiple of the sample period");
  read_outputs(r, c);
  c.limits = read_limits(r.doc(), "/limits");
  c.log_period = r.duration("/log_period", Sign::non_negative);
  c.warmup = r.duration("/warmup", Sign::non_negative);
  if (c.warmup % c.sample_period != 0) r.fail("/warmup", "must be a multiple of the sample period");
  {
    const auto& s = r.require("/seed");
    if (!s.is_number_integer() || s.get<long long>() < 0)
      r.fail("/seed", "expected a non-negative integer, got " + s.dump());
    c.seed = s.get<std::uint64_t>();
  }
  c.solver.method = r.string("/solver/method");
  c.solver.rtol = r.number("/solver/rtol");
  c.solver.atol = r.number("/solver/atol");
  if (c.solver.rtol <= 0) r.fail("/solver/rtol", "must be > 0");
  if (c.solver.atol <= 0) r.fail("/solver/atol", "must be > 0");
  c.solver.max_step_s = to_seconds(r.duration("/solver/max_step", c.sample_period));
  c.solver.initial_step_s = to_seconds(r.duration("/solver/initial_step", Sign::non_negative));
  read_fixed_step(r, c);

  c.plant_plugin = r.string("/plant/plugin", "");
  r.ensure_object("/plant/params", "/plant");
  c.solver.communication_step = c.sample_period;
  if (r.find("/plant/communication_step")) {
    c.solver.communication_step = r.duration("/plant/communication_step");
    c.solver.communication_step_given = true;
    if (c.solver.communication_step <= 0 || c.sample_period % c.solver.communication_step != 0)
      r.fail("/plant/communication_step", fmt::format("{} s does not divide the sample period ({} s)",
                                                      to_seconds(c.solver.communication_step),
                                                      to_seconds(c.sample_period)));
  }
  // "steady_state" (all solved), or per state a number or "steady_state".
  if (const auto* init = r.find("/plant/initial"); init && init->is_object())
    for (const auto& [k, v] : init->items())
      if (v.is_number()) c.initial_state[k] = r.number(child_pointer("/plant/initial", k));
  if (const auto* acts = r.find("/actuators"))
    for (const auto& [mv, spec] : acts->items()) {
      ActuatorConfig a;
      const std::string at = child_pointer("/actuators", mv);
      a.lag = r.duration(at + "/lag", Sign::non_negative);
      // No initial: the assembly takes the plant's nominal for the input, or refuses.
      if (const auto* init = r.find(at + "/initial"); init && init->is_string())
        a.initial = init->get<std::string>();
      else if (init)
        a.initial_value = r.number(at + "/initial");
      c.actuators[mv] = a;
    }
  if (const auto* noise = r.find("/noise"))
    for (const auto& [sig, spec] : noise->items()) {
      const std::string at = child_pointer("/noise", sig) + "/sigma";
      double sigma = r.number(at);
      if (sigma < 0) r.fail(at, "must not be negative");
      c.noise_sigma[sig] = sigma;
    }
  read_plugin_path(r, c);
  read_metrics(r, c);
  read_report(r, c);
}

/** The keys an architecture holds; with @p whole, also how they fit the
 *  scenario's (c already holds the scenario part). */
void read_architecture_part(Reader& r, RunConfig& c, bool whole) {
  c.architecture = r.string("/architecture", "architecture");
  if (!whole)
    read_plugin_path(r, c);
  if (const auto* agents = r.find("/agents")) {
    for (std::size_t i = 0; i < agents->size(); ++i) {
      const std::string at = "/agents/" + std::to_string(i);
      ElementConfig e = read_element(r, at, c, true);
      for (const auto& other : c.agents)
        if (other.name == e.name) r.fail(at + "/name", "duplicate agent name '" + e.name + "'");
      c.agents.push_back(e);
    }
  }
  const bool has_orch = r.find("/orchestrator") != nullptr;
  const bool has_ctrl = r.find("/controller") != nullptr;
  if (has_orch == has_ctrl)
    r.fail("", has_orch ? "give either 'orchestrator' or 'controller', not both"
                        : "missing required key 'orchestrator' (or 'controller')");
  c.arbiter_is_controller = has_ctrl;
  c.arbiter = read_element(r, has_ctrl ? "/controller" : "/orchestrator", c, false);
  if (has_ctrl && !c.agents.empty())
    r.fail("/agents", "a controller sets the MVs itself; it takes no agents");
  if (const auto* cond = has_ctrl ? r.find("/controller/conditioning") : nullptr)
    for (const auto& [mv, spec] : cond->items()) {
      MvConditioning m;
      m.mv = mv;
      m.pointer = child_pointer("/controller/conditioning", mv);
      if (spec.contains("clip")) {
        const double lo = r.number(m.pointer + "/clip/0"), hi = r.number(m.pointer + "/clip/1");
        if (!(lo <= hi)) r.fail(m.pointer + "/clip", fmt::format("lo ({}) must not exceed hi ({})", lo, hi));
        m.clip = std::make_pair(lo, hi);
      }
      if (spec.contains("rate_limit")) m.rate_limit = r.number(m.pointer + "/rate_limit");
      c.conditioning.push_back(std::move(m));
    }
  if (r.find("/supervisor")) {
    SupervisorConfig s;
    s.pointer = "/supervisor";
    s.plugin = r.string("/supervisor/plugin");
    s.rate_window = r.duration("/supervisor/rate_window");
    // supervisory_period and the sample period are the scenario's: an
    // architecture read alone has neither.
    if (whole) {
      s.period = r.duration("/supervisory_period");
      if (s.period % c.sample_period != 0)
        r.fail("/supervisory_period", fmt::format("must be a multiple of the sample period ({} s)",
                                                  to_seconds(c.sample_period)));
      if (s.rate_window % c.sample_period != 0)
        r.fail("/supervisor/rate_window", fmt::format("must be a multiple of the sample period ({} s)",
                                                      to_seconds(c.sample_period)));
    }
    if (has_ctrl) r.fail("/supervisor", "a supervisor tunes an orchestrator; a controller has none to tune");
    r.ensure_object("/supervisor/params", "/supervisor");
    c.supervisor = s;
  }
  c.llm_deadline_s = to_seconds(r.duration("/llm_deadline"));
  if (!whole) return;
  // Every periodic element starts at -warmup and must land on t = 0.
  for (const auto& e : c.agents)
    if (c.warmup % e.period != 0)
      r.fail("/warmup", fmt::format("must be a multiple of agent {}'s period ({} s)", e.name, to_seconds(e.period)));
  if (c.warmup % c.arbiter.period != 0)
    r.fail("/warmup", fmt::format("must be a multiple of the {}'s period ({} s)", c.arbiter.plugin,
                                  to_seconds(c.arbiter.period)));
}

}  // namespace

RunConfig read_run_config(Document& doc, ConfigPart part) {
  Reader r(doc);
  RunConfig c;
  if (part != ConfigPart::architecture) read_scenario_part(r, c);
  if (part != ConfigPart::scenario) read_architecture_part(r, c, part == ConfigPart::run);
  return c;
}

}  // namespace arcmas
