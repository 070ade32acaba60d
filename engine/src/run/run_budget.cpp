#include "run/run_budget.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include <fmt/format.h>

#include "base/errors.hpp"
#include "codec/compression.hpp"

namespace arcmas {

namespace {

// What the writers put in a line, calibrated on real runs of the shipped
// scenarios and architectures of both shipped plants, at levels full,
// decimated and metrics, with compression none, gzip and zstd at level 1
// (docs/outputs.md, "How large a run directory is", gives the command that
// measures them, tools/bench/output_sizes.py). Each constant is the
// rounded middle of what it prints (decimated measured as well, at
// record_period 60 s on Case IIB and 600 s on the four-day scenario; and
// the harsh day with Rule-MAS, nonminphase with its PI loops). The
// whole estimate of every one of these runs, at each level and codec
// measured, is within 25 % of what the run wrote: 0.85-1.19 of it. A part
// alone can be further off (an event log 0.6-1.5x, a compressed
// orchestrator log up to 2x): the parts that dominate a run are the close
// ones. A run cut to an hour or so is within a factor of two: early in a
// scenario its columns hold shorter numbers and compress better.
namespace calibrated {
// trajectory.csv, plain, bytes a column with its comma: a state or its
// measurement, a double to the last bit, 17.9-18.9; an MV or its lag 2-19
// (short while it sits at a bound or a round value, 13 on average); a
// disturbance or schedule, piecewise constant in the shipped scenarios,
// 2-6 (18.4 where a profile ramps, the four-day T_out); t 4.6-6.7; a
// label column 1-10. Measured lines: Case IIB 180, four-day 197,
// quadruple tank 236 (this gives 193, 193, 230).
constexpr double kTrajectoryTime = 6.0;
constexpr double kTrajectoryState = 18.5;
constexpr double kTrajectoryCommand = 13.0;
constexpr double kTrajectoryProfile = 3.5;
constexpr double kTrajectoryValue = 9.0;  // a column of none of these kinds
constexpr double kTrajectoryLabel = 5.5;
// Plain bytes a line of an agent's log: 470-512 for an agent with an LLM
// (every poll); 175-186 for a rule agent (every poll: its mode is news);
// 161-163 for a PI agent (logged on change). The orchestrator (or a
// controller's own log of its steps in orchestrator.jsonl) 242-401, 1308
// for the LLM monolith's; a supervisor tick 1466-1570; controller.jsonl
// 1256 (the monolith's).
constexpr double kAgentLlmLine = 500;
constexpr double kAgentPolledLine = 185;
constexpr double kAgentLine = 162;
constexpr double kOrchestratorLine = 320;
constexpr double kLlmControllerStepLine = 1300;
constexpr double kSupervisorLine = 1500;
constexpr double kControllerLine = 1260;
// A logged-on-change agent writes a line every log_period and at each
// change between: 1.0-1.3 lines a log_period, never more than one a poll.
// The orchestrator's winner changes only when what it combines changes:
// when every agent (or a controller's LLM) is polled at a multiple of its
// log cadence, each change falls on a periodic record and it writes one
// line a log_period (Case IIB B, C, Rule-MAS: 1.0-1.03); with agents
// polled faster (PI loops at the sample period) 1.3 (Case IIB) to 1.96
// (four-day) lines a log_period.
constexpr double kChangeLines = 1.3;
constexpr double kOrchestratorChangeLines = 1.5;
// llm/calls.jsonl verbatim, a line per call: the request's messages are
// the prompt templates the caller names, filled in, and then its context,
// answer schema and answer. An operator agent's line is the bytes of its
// templates plus 1850 (Case IIB 6460-6530 for 4788 template bytes, the
// quadruple tank 3340 for 1487); the LLM monolith fills in lists of
// signals and a history (1.85x its templates, plus 1650: 4671); the LLM
// supervisor 1.6x plus 3700 (7810). A caller that names no template:
// 4600. Deduplicated, a message or schema of 256 bytes or more written
// before is a hash: what stays of a call is its fixed part less the
// schema's repeat (435) and a quarter of its filled-in templates (the
// state message; the system and identity messages repeat). Measured: B
// 2600 a call, the quadruple tank 2085, the monolith 2307 (0.85-1.0 of
// this); a caller with no template 0.4 of its line.
struct CallLine {
  double template_factor, fixed;
};
constexpr CallLine kAgentCall{1.0, 1850};
constexpr CallLine kControllerCall{1.85, 1650};
constexpr CallLine kSupervisorCall{1.6, 3700};
constexpr double kCassetteCall = 4600;
constexpr double kDeduplicatedSchema = 435;
constexpr double kDeduplicatedTemplates = 0.25;
constexpr double kDeduplicated = 0.4;
// manifest.json holds the resolved document pretty-printed (2.2-2.6 bytes
// for each byte of its compact JSON), the prompts' text and about 1 kB
// more (plugins, inputs, files); metrics.json about 1 kB.
constexpr double kManifestPerDocumentByte = 2.4;
constexpr double kFixed = 2000;
// Compressed bytes over plain, at level 1 (higher levels write less). A
// log whose records repeat from one line to the next (an agent polled with
// a mode, an orchestrator whose inputs are held between polls, a
// supervisor) compresses several times better than one whose every line
// holds new doubles (a PI agent's log, the orchestrator of PI loops):
//                                         gzip        zstd
// trajectory.csv                          0.26-0.33   0.21-0.28
// agents polled with a mode               0.12-0.15   0.11-0.13
// agents logged on change (PI)            0.26-0.30   0.23-0.25
// orchestrator, inputs held between polls 0.04-0.09   0.017-0.07
// orchestrator of PI loops                0.16-0.22   0.12-0.20
// supervisor.jsonl, controller.jsonl      0.10-0.14   0.07-0.11
// calls.jsonl verbatim                    0.07-0.095  (see below)
// calls.jsonl deduplicated                0.10-0.12   (see below)
// zstd's window holds the earlier calls' prompts, so what it writes of a
// call is what changed: 175-210 bytes a call, in either cassette format,
// whatever the prompts' length.
struct Ratios {
  double trajectory, polled_log, changed_log, held_orchestrator, orchestrator, other_log, cassette, deduplicated;
};
constexpr Ratios kGzip{0.30, 0.14, 0.28, 0.05, 0.20, 0.12, 0.085, 0.11};
constexpr Ratios kZstd{0.25, 0.12, 0.24, 0.03, 0.18, 0.09, 0, 0};  // its cassette: kZstdCall
constexpr double kZstdCall = 190;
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

/** Bytes of the prompt templates the element at @p pointer names: every
 *  string among its keys' values that is the name of one, each once. */
double named_prompt_bytes(const Document& doc, const std::string& pointer, const PromptFiles& prompts) {
  const nlohmann::json::json_pointer p(pointer);
  if (prompts.empty() || !doc.json.contains(p)) return 0;
  std::set<std::string> names;
  std::vector<const nlohmann::json*> todo{&doc.json.at(p)};
  while (!todo.empty()) {
    const nlohmann::json* j = todo.back();
    todo.pop_back();
    if (j->is_string()) names.insert(j->get<std::string>());
    if (j->is_structured())
      for (const auto& v : *j) todo.push_back(&v);
  }
  double bytes = 0;
  for (const auto& f : prompts.files())
    if (names.count(f.name)) bytes += static_cast<double>(f.text.size());
  return bytes;
}

/** Plain bytes of one call of a caller whose templates are @p template_bytes,
 *  in the cassette format @p deduplicated or not. */
double call_line(const calibrated::CallLine& kind, double template_bytes, bool deduplicated) {
  using namespace calibrated;
  if (template_bytes <= 0) return kCassetteCall * (deduplicated ? kDeduplicated : 1.0);
  if (deduplicated)
    return kind.fixed - kDeduplicatedSchema + kDeduplicatedTemplates * kind.template_factor * template_bytes;
  return kind.fixed + kind.template_factor * template_bytes;
}

/** True when @p period is a whole multiple of @p cadence. */
bool multiple_of(SimTime period, SimTime cadence) { return cadence > 0 && period > 0 && period % cadence == 0; }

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
  // The manifest and metrics.json: the resolved document, the prompts.
  double prompt_bytes = 0;
  for (const auto& f : a.prompts.files()) prompt_bytes += static_cast<double>(f.text.size());
  total_.bytes = calibrated::kFixed + prompt_bytes +
                 calibrated::kManifestPerDocumentByte * static_cast<double>(doc.json.dump().size());

  if (records) {
    // A number per column (t, states, measurements, MVs, lags, disturbances,
    // schedules), a label per MV twice (its winner and its conditioning).
    using namespace calibrated;
    const double states = 2.0 * static_cast<double>(a.state_names.size());  // and their measurements
    const double commands = static_cast<double>(a.input_names.size() + a.columns.lagged_inputs.size());
    const double profiles = static_cast<double>(a.disturbance_names.size() + a.schedule_names.size());
    const double other =
        std::max(0.0, static_cast<double>(a.columns.names.size()) - 1 - states - commands - profiles);
    const double labels = 2.0 * static_cast<double>(a.input_names.size());
    // At most N significant digits: N, a sign, a point, an exponent now and
    // then, where a double to the last bit has 17.
    const double digits = o.significant_digits > 0 ? std::min(1.0, (o.significant_digits + 2) / 18.0) : 1.0;
    const double line = kTrajectoryTime + (states * kTrajectoryState + commands * kTrajectoryCommand) * digits +
                        profiles * kTrajectoryProfile + other * kTrajectoryValue + labels * kTrajectoryLabel;
    const std::string key =
        doc.map.written("/record_period") ? "/record_period" : "/sample_period";
    add("trajectory.csv", events(c.duration, c.record_period) + 1, line, ratio ? ratio->trajectory : 1,
        blame(c.duration, c.record_period, key));
  }
  if (scenario_only) return;

  // The LLM callers: what the budget counts as calls, and what each
  // writes into the cassette.
  struct Caller {
    double calls;
    SimTime period;
    std::string key, who;
    double line;  // plain bytes a call, in the cassette's format
  };
  std::vector<Caller> callers;
  double agent_lines = 0, agent_bytes_plain = 0, agent_bytes = 0;
  SimTime agent_cadence = 0;
  std::string agent_key;
  const std::string arbiter_at = c.arbiter_is_controller ? "/controller" : "/orchestrator";
  const std::string arbiter_key = period_key(doc, arbiter_at);
  const SimTime arbiter_cadence = std::max(c.arbiter.period, c.log_period);
  // Whether what the arbiter combines changes only on its periodic records.
  bool inputs_held = !a.agents.empty();
  for (std::size_t i = 0; i < a.agents.size(); ++i) {
    const AgentSlot& s = a.agents[i];
    const std::string at = "/agents/" + std::to_string(i);
    const std::string key = period_key(doc, at);
    const bool llm = !s.instance->backend_references().empty();
    if (!multiple_of(s.config.period, arbiter_cadence)) inputs_held = false;
    if (llm)
      callers.push_back({events(span, s.config.period), s.config.period, key, "agent " + s.config.name,
                         call_line(calibrated::kAgentCall, named_prompt_bytes(doc, at, a.prompts),
                                   o.dedup_cassette)});
    if (!records) continue;
    const double polls = events(c.duration, s.config.period);
    const SimTime cadence = s.log_every_poll ? s.config.period : std::max(s.config.period, s.config.log_period);
    const double lines = s.log_every_poll ? polls : std::min(polls, events(c.duration, cadence) * calibrated::kChangeLines);
    const double plain = lines * (llm ? calibrated::kAgentLlmLine
                                  : s.log_every_poll ? calibrated::kAgentPolledLine
                                                     : calibrated::kAgentLine);
    agent_lines += lines;
    agent_bytes_plain += plain;
    agent_bytes += plain * (ratio ? (s.log_every_poll ? ratio->polled_log : ratio->changed_log) : 1.0);
    if (agent_cadence == 0 || cadence < agent_cadence) {
      agent_cadence = cadence;
      agent_key = key;
    }
  }
  if (agent_lines > 0)
    add("agents/*.jsonl", agent_lines, agent_bytes_plain / agent_lines, agent_bytes / agent_bytes_plain,
        blame(c.duration, agent_cadence, agent_key));

  const bool llm_controller = c.arbiter_is_controller && !a.arbiter->backend_references().empty();
  if (llm_controller) {
    // A controller may ask its LLM less often than it steps; its
    // describe() then says how often ("llm_period_s").
    SimTime period = c.arbiter.period;
    std::string key = arbiter_key;
    const nlohmann::json described = a.arbiter->describe();
    if (const auto it = described.find("llm_period_s"); it != described.end() && it->is_number() && *it > 0) {
      period = static_cast<SimTime>(std::llround(it->get<double>() * 1e6));
      key = "/controller";
    }
    inputs_held = multiple_of(period, arbiter_cadence);
    callers.push_back({events(span, period), period, key, "controller " + c.arbiter.plugin,
                       call_line(calibrated::kControllerCall, named_prompt_bytes(doc, "/controller", a.prompts),
                                 o.dedup_cassette)});
    if (records)
      add("controller.jsonl", events(c.duration, period), calibrated::kControllerLine, ratio ? ratio->other_log : 1,
          blame(c.duration, period, key));
  }
  if (records) {
    const double lines =
        inputs_held ? events(c.duration, arbiter_cadence)
                    : std::min(events(c.duration, c.arbiter.period),
                               events(c.duration, arbiter_cadence) * calibrated::kOrchestratorChangeLines);
    add("orchestrator.jsonl", lines,
        llm_controller ? calibrated::kLlmControllerStepLine : calibrated::kOrchestratorLine,
        ratio ? (inputs_held ? ratio->held_orchestrator : ratio->orchestrator) : 1,
        blame(c.duration, arbiter_cadence, arbiter_key));
  }
  if (c.supervisor) {
    if (!a.supervisor->backend_references().empty())
      callers.push_back({events(span, c.supervisor->period), c.supervisor->period, "/supervisory_period",
                         "supervisor " + c.supervisor->plugin,
                         call_line(calibrated::kSupervisorCall, named_prompt_bytes(doc, "/supervisor", a.prompts),
                                   o.dedup_cassette)});
    if (records)
      add("supervisor.jsonl", events(c.duration, c.supervisor->period), calibrated::kSupervisorLine,
          ratio ? ratio->other_log : 1, blame(c.duration, c.supervisor->period, "/supervisory_period"));
  }

  const Caller* most = nullptr;
  double cassette_plain = 0;
  for (const auto& caller : callers) {
    total_.llm_calls += caller.calls;
    cassette_plain += caller.calls * caller.line;
    if (!most || caller.calls > most->calls) most = &caller;
  }
  if (most) {
    llm_key_ = blame(span, most->period, most->key);
    llm_why_ = fmt::format("{} calls of {} every {}", count_text(most->calls), most->who, seconds_text(most->period));
    if (o.keep_cassette && total_.llm_calls > 0) {
      // zstd keeps what repeats in its window: a call costs what changed.
      const double cassette_ratio = o.compression == Compression::zstd
                                        ? calibrated::kZstdCall * total_.llm_calls / cassette_plain
                                        : ratio ? (o.dedup_cassette ? ratio->deduplicated : ratio->cassette)
                                                : 1.0;
      add("llm/calls.jsonl", total_.llm_calls, cassette_plain / total_.llm_calls, cassette_ratio, llm_key_);
    }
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
