#include "run/run_budget.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "base/errors.hpp"
#include "codec/compression.hpp"

namespace arcmas {

namespace {

// What the writers put in a line, calibrated on real runs: the shipped
// architectures on Case IIB (74 000 s), A on the four-day scenario and the
// quadruple tank's minphase with its PI and LLM architectures, at levels
// full and metrics, with compression none, gzip and zstd at level 1:
//   tools/bench/output_sizes.py build/release/bin/arcmas \
//     scenarios/cowbarn/case_iib.yaml,scenarios/cowbarn/{arc,arc_mas,rule_mas,llm_mas_b,llm_mas_c,monolith_d}.yaml \
//     scenarios/cowbarn/case_iib.yaml,scenarios/cowbarn/llm_mas_b.yaml,outputs.cassette=deduplicated \
//     scenarios/cowbarn/mixed_4day.yaml,scenarios/cowbarn/arc_mas.yaml \
//     scenarios/quadtank/minphase.yaml,scenarios/quadtank/minphase_{pi,llm}.yaml
// (bash's braces make one RUN per architecture). Each constant is the
// rounded middle of what it prints. Measured
// spread around these: trajectory 0.8-1.1x, event logs 0.5-1.5x, cassette
// 0.6-1.2x, compressed files up to 2x either way (a constant column or a
// repeated record compresses far better than a noisy one).
namespace calibrated {
// trajectory.csv, plain: 7.8-11.5 bytes a number with its comma (Case IIB
// 7.9, four-day 8.7, quadruple tank 11.5), 4.2-8 a label column.
constexpr double kTrajectoryValue = 9.0;
constexpr double kTrajectoryLabel = 5.5;
// Plain bytes a line: agents polled every poll with an LLM answer 470-512;
// PI and rule agents 161-185; the orchestrator (or a controller's own log
// of its steps in orchestrator.jsonl) 243-401, 1308 for the LLM monolith's;
// a supervisor tick 1570; controller.jsonl 1256 (the monolith's).
constexpr double kAgentLlmLine = 500;
constexpr double kAgentLine = 170;
constexpr double kOrchestratorLine = 350;
constexpr double kSupervisorLine = 1600;
constexpr double kControllerLine = 1300;
// A logged-on-change agent or orchestrator writes a line every log_period
// and at each change between: 1.0-1.3 lines (1.96 for the four-day
// orchestrator) a log_period, never more than one a poll.
constexpr double kChangeLines = 1.3;
// llm/calls.jsonl: 3340 (quadruple tank) to 6510 (Case IIB B and C) bytes a
// call verbatim, 4670 for the monolith; deduplicated, 0.4 of that.
constexpr double kCassetteCall = 4600;
constexpr double kDeduplicated = 0.4;
// The manifest (9-30 kB: the resolved document, the prompts' text) and
// metrics.json (about 1 kB).
constexpr double kFixed = 15000;
// Compressed bytes over plain, at level 1 (higher levels write less):
//                               gzip   zstd
// trajectory.csv                0.26-0.33  0.21-0.28
// agents, orchestrator, ...     0.05-0.30  0.04-0.24
// calls.jsonl verbatim          0.07-0.10  0.03-0.06
// calls.jsonl deduplicated      0.10       0.07
struct Ratios {
  double trajectory, log, cassette, deduplicated;
};
constexpr Ratios kGzip{0.30, 0.20, 0.09, 0.10};
constexpr Ratios kZstd{0.25, 0.15, 0.035, 0.07};
}  // namespace calibrated

/** Events of period @p p in [start, end): ceil((end - start) / p). */
double events(SimTime span, SimTime p) {
  if (p <= 0 || span <= 0) return 0;
  return std::ceil(static_cast<double>(span) / static_cast<double>(p));
}

/** Which of the duration and a period makes a count large: the one
 *  further from its usual scale (a day; a second), on a log scale. */
std::string blame(SimTime duration, SimTime period, const std::string& period_key) {
  const double d = std::log10(to_seconds(duration) / 86400.0);
  const double p = std::log10(1.0 / std::max(to_seconds(period), 1e-9));
  return d > p ? "/duration" : period_key;
}

/** The key of an element's period: where `period: operator` or `sample`
 *  sends it, or its own. */
std::string period_key(const Document& doc, const std::string& element) {
  const nlohmann::json::json_pointer p(element + "/period");
  if (!doc.json.contains(p)) return "/sample_period";
  const auto& v = doc.json.at(p);
  if (v == "operator") return "/operator_period";
  if (v == "sample") return "/sample_period";
  return element + "/period";
}

std::string seconds_text(SimTime t) { return fmt::format("{:g} s", to_seconds(t)); }

}  // namespace

RunBudget::RunBudget(const Document& doc, const Assembly& a, bool scenario_only) {
  const RunConfig& c = a.config;
  const OutputConfig& o = c.outputs;
  const SimTime span = c.duration + c.warmup;  // samples and polls from -warmup; records from t = 0
  const bool records = o.level != OutputConfig::Level::metrics;
  const calibrated::Ratios* ratio = o.compression == Compression::gzip   ? &calibrated::kGzip
                                    : o.compression == Compression::zstd ? &calibrated::kZstd
                                                                         : nullptr;
  auto add = [&](std::string file, double lines, double plain, double compressed_ratio, std::string key) {
    if (lines <= 0) return;
    const double bytes = lines * plain * (ratio ? compressed_ratio : 1.0);
    total_.bytes += bytes;
    parts_.push_back({output_file_name(o, file), lines, bytes, std::move(key)});
  };

  total_.samples = events(span, c.sample_period);
  samples_key_ = blame(span, c.sample_period, "/sample_period");
  samples_why_ = fmt::format("{}{} at a sample period of {}", seconds_text(c.duration),
                             c.warmup > 0 ? " and a warmup of " + seconds_text(c.warmup) : std::string(),
                             seconds_text(c.sample_period));
  total_.bytes = calibrated::kFixed;

  if (records) {
    // A number per column (t, states, measurements, MVs, lags, disturbances,
    // schedules), a label per MV twice (its winner and its conditioning).
    const double values = static_cast<double>(a.columns.names.size());
    const double labels = 2.0 * static_cast<double>(a.input_names.size());
    double per_value = calibrated::kTrajectoryValue;
    if (o.significant_digits > 0) per_value *= std::min(1.0, (o.significant_digits + 2) / 18.0);
    const std::string key =
        doc.map.written("/record_period") ? "/record_period" : "/sample_period";
    add("trajectory.csv", events(c.duration, c.record_period) + 1,
        values * per_value + labels * calibrated::kTrajectoryLabel, ratio ? ratio->trajectory : 1,
        blame(c.duration, c.record_period, key));
  }
  if (scenario_only) return;

  // The LLM callers: what the budget counts as calls.
  struct Caller {
    double calls;
    SimTime period;
    std::string key, who;
  };
  std::vector<Caller> callers;
  double agent_lines = 0, agent_bytes_plain = 0;
  SimTime agent_cadence = 0;
  std::string agent_key;
  for (std::size_t i = 0; i < a.agents.size(); ++i) {
    const AgentSlot& s = a.agents[i];
    const std::string at = "/agents/" + std::to_string(i);
    const std::string key = period_key(doc, at);
    const bool llm = !s.instance->backend_references().empty();
    if (llm) callers.push_back({events(span, s.config.period), s.config.period, key, "agent " + s.config.name});
    if (!records) continue;
    const double polls = events(c.duration, s.config.period);
    const SimTime cadence = s.log_every_poll ? s.config.period : std::max(s.config.period, s.config.log_period);
    const double lines = s.log_every_poll ? polls : std::min(polls, events(c.duration, cadence) * calibrated::kChangeLines);
    agent_lines += lines;
    agent_bytes_plain += lines * (llm || s.log_every_poll ? calibrated::kAgentLlmLine : calibrated::kAgentLine);
    if (agent_cadence == 0 || cadence < agent_cadence) {
      agent_cadence = cadence;
      agent_key = key;
    }
  }
  if (agent_lines > 0)
    add("agents/*.jsonl", agent_lines, agent_bytes_plain / agent_lines, ratio ? ratio->log : 1,
        blame(c.duration, agent_cadence, agent_key));

  const std::string arbiter_at = c.arbiter_is_controller ? "/controller" : "/orchestrator";
  const std::string arbiter_key = period_key(doc, arbiter_at);
  if (records) {
    const SimTime cadence = std::max(c.arbiter.period, c.log_period);
    add("orchestrator.jsonl",
        std::min(events(c.duration, c.arbiter.period), events(c.duration, cadence) * calibrated::kChangeLines),
        calibrated::kOrchestratorLine, ratio ? ratio->log : 1, blame(c.duration, cadence, arbiter_key));
  }
  if (c.arbiter_is_controller && !a.arbiter->backend_references().empty()) {
    // A controller may ask its LLM less often than it steps; its
    // describe() then says how often ("llm_period_s").
    SimTime period = c.arbiter.period;
    std::string key = arbiter_key;
    const nlohmann::json described = a.arbiter->describe();
    if (const auto it = described.find("llm_period_s"); it != described.end() && it->is_number() && *it > 0) {
      period = static_cast<SimTime>(std::llround(it->get<double>() * 1e6));
      key = "/controller";
    }
    callers.push_back({events(span, period), period, key, "controller " + c.arbiter.plugin});
    if (records)
      add("controller.jsonl", events(c.duration, period), calibrated::kControllerLine, ratio ? ratio->log : 1,
          blame(c.duration, period, key));
  }
  if (c.supervisor) {
    if (!a.supervisor->backend_references().empty())
      callers.push_back({events(span, c.supervisor->period), c.supervisor->period, "/supervisory_period",
                         "supervisor " + c.supervisor->plugin});
    if (records)
      add("supervisor.jsonl", events(c.duration, c.supervisor->period), calibrated::kSupervisorLine,
          ratio ? ratio->log : 1, blame(c.duration, c.supervisor->period, "/supervisory_period"));
  }

  const Caller* most = nullptr;
  for (const auto& caller : callers) {
    total_.llm_calls += caller.calls;
    if (!most || caller.calls > most->calls) most = &caller;
  }
  if (most) {
    llm_key_ = blame(span, most->period, most->key);
    llm_why_ = fmt::format("{} calls of {} every {}", count_text(most->calls), most->who, seconds_text(most->period));
    if (o.keep_cassette)
      add("llm/calls.jsonl", total_.llm_calls,
          calibrated::kCassetteCall * (o.dedup_cassette ? calibrated::kDeduplicated : 1.0),
          ratio ? (o.dedup_cassette ? ratio->deduplicated : ratio->cassette) : 1, llm_key_);
  }
}

void RunBudget::check(const Document& doc, const Budget& limit) const {
  auto raise = [](const char* key, const std::string& value) {
    return fmt::format("raise it with limits: {{{}: {}}} in the scenario, or --set limits.{}={}", key, value, key,
                       value);
  };
  if (total_.bytes > limit.bytes) {
    const Part* biggest = nullptr;
    for (const auto& p : parts_)
      if (!biggest || p.bytes > biggest->bytes) biggest = &p;
    std::string value = bytes_text(limit_above(total_.bytes));
    value.erase(std::remove(value.begin(), value.end(), ' '), value.end());
    throw ConfigError(locate(
        doc.map, biggest ? biggest->key : "/duration",
        fmt::format("this run would write about {}{} (limit {} per run); {}", bytes_text(total_.bytes),
                    biggest ? fmt::format(", {} of it {} lines of {}", bytes_text(biggest->bytes),
                                          count_text(biggest->lines), biggest->file)
                            : std::string(),
                    bytes_text(limit.bytes), raise("run_bytes", value))));
  }
  if (total_.llm_calls > limit.llm_calls)
    throw ConfigError(locate(doc.map, llm_key_,
                             fmt::format("this run would make about {} LLM calls ({}; limit {} per run); {}",
                                         count_text(total_.llm_calls), llm_why_, count_text(limit.llm_calls),
                                         raise("run_llm_calls", count_text(limit_above(total_.llm_calls))))));
  if (total_.samples > limit.samples)
    throw ConfigError(locate(doc.map, samples_key_,
                             fmt::format("this run would take {} samples ({}; limit {} per run); {}",
                                         count_text(total_.samples), samples_why_, count_text(limit.samples),
                                         raise("run_samples", count_text(limit_above(total_.samples))))));
}

std::string RunBudget::summary() const {
  return fmt::format("{} samples, {} LLM calls, about {}", count_text(total_.samples), count_text(total_.llm_calls),
                     bytes_text(total_.bytes));
}

}  // namespace arcmas
