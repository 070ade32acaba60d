#include "report/figure_data.hpp"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstring>
#include <exception>
#include <fstream>
#include <map>
#include <set>
#include <thread>

#include <fmt/format.h>

#include "arcmas/duration.hpp"
#include "arcmas/toolkit/bounded_json.hpp"
#include "base/errors.hpp"
#include "codec/output_file.hpp"
#include "output/csv_field.hpp"
#include "output/log.hpp"
#include "output/output_compare.hpp"
#include "run/json_files.hpp"

#include <spdlog/logger.h>

namespace arcmas {

namespace fs = std::filesystem;
using nlohmann::json;

ColumnReduction::ColumnReduction(double t_from, double t_to, std::size_t columns)
    : t_from_(t_from), t_to_(t_to), min_(columns), max_(columns), last_(columns) {
  if (columns == 0 || !(t_from < t_to)) throw std::invalid_argument("ColumnReduction: an empty window or no column");
}

std::optional<std::size_t> ColumnReduction::bucket(double t) const {
  if (!(t >= t_from_ && t <= t_to_)) return std::nullopt;
  const auto n = last_.size();
  const auto i = static_cast<std::size_t>((t - t_from_) / (t_to_ - t_from_) * static_cast<double>(n));
  return std::min(i, n - 1);  // t_to itself belongs to the last bucket
}

double ColumnReduction::centre(std::size_t i) const {
  return t_from_ + (static_cast<double>(i) + 0.5) * (t_to_ - t_from_) / static_cast<double>(last_.size());
}

void ColumnReduction::add(double t, double y) {
  if (!std::isfinite(y)) return;
  const auto b = bucket(t);
  if (!b) return;
  auto& lo = min_[*b];
  auto& hi = max_[*b];
  if (!lo || y < *lo) lo = y;
  if (!hi || y > *hi) hi = y;
  last_[*b] = y;
}

ColumnReduction reduce_steps(const std::vector<double>& times, const std::vector<double>& values, double t_from,
                             double t_to, std::size_t columns, double t_end) {
  ColumnReduction r(t_from, t_to, columns);
  const double width = (t_to - t_from) / static_cast<double>(columns);
  for (std::size_t k = 0; k < times.size() && k < values.size(); ++k) {
    // The value holds on [times[k], next): it is in every bucket that span touches.
    const double a = std::max(times[k], t_from);
    const double b = std::min(k + 1 < times.size() ? times[k + 1] : t_end, t_to);
    if (!(a <= b)) continue;
    const auto first = r.bucket(a), last = r.bucket(b);
    if (!first || !last) continue;
    for (std::size_t i = *first; i <= *last; ++i) {
      // A span that ends exactly where bucket i starts holds nowhere in it.
      if (i > *first && b <= t_from + static_cast<double>(i) * width && k + 1 < times.size()) break;
      r.add(std::clamp(r.centre(i), a, b), values[k]);
    }
  }
  return r;
}

std::vector<Span> spans_of(const std::vector<double>& times, const std::vector<std::size_t>& states, double t_end,
                           double t_from, double t_to) {
  std::vector<Span> out;
  for (std::size_t k = 0; k < times.size() && k < states.size(); ++k) {
    const double a = std::max(times[k], t_from);
    const double b = std::min(k + 1 < times.size() ? times[k + 1] : t_end, t_to);
    if (!(b > a)) continue;
    if (!out.empty() && out.back().state == states[k] && out.back().t1 == a)
      out.back().t1 = b;
    else
      out.push_back({a, b, states[k]});
  }
  return out;
}

std::vector<Span> spans_at_columns(const std::vector<Span>& spans, double t_from, double t_to, std::size_t columns) {
  const ColumnReduction grid(t_from, t_to, columns);
  const double width = (t_to - t_from) / static_cast<double>(columns);
  auto edge = [&](std::size_t i) { return i == columns ? t_to : t_from + static_cast<double>(i) * width; };
  std::vector<std::vector<std::pair<std::size_t, double>>> held(columns);  // per column: (state, time held)
  for (const auto& s : spans) {
    const auto first = grid.bucket(std::max(s.t0, t_from)), last = grid.bucket(std::min(s.t1, t_to));
    if (!first || !last) continue;
    for (std::size_t i = *first; i <= *last; ++i) {
      const double d = std::min(s.t1, edge(i + 1)) - std::max(s.t0, edge(i));
      if (!(d > 0)) continue;
      auto it = std::find_if(held[i].begin(), held[i].end(), [&](const auto& p) { return p.first == s.state; });
      if (it == held[i].end())
        held[i].push_back({s.state, d});
      else
        it->second += d;
    }
  }
  std::vector<Span> out;
  for (std::size_t i = 0; i < columns; ++i) {
    if (held[i].empty()) continue;
    const auto best = std::min_element(held[i].begin(), held[i].end(), [](const auto& a, const auto& b) {
      return a.second != b.second ? a.second > b.second : a.first < b.first;
    });
    const double a = edge(i), b = edge(i + 1);
    if (!out.empty() && out.back().state == best->first && out.back().t1 == a)
      out.back().t1 = b;
    else
      out.push_back({a, b, best->first});
  }
  return out;
}

SeedEnvelope seed_envelope(const std::vector<const ColumnReduction*>& seeds) {
  SeedEnvelope e;
  const std::size_t n = seeds.empty() ? 0 : seeds.front()->columns();
  e.median.resize(n);
  e.lo.resize(n);
  e.hi.resize(n);
  std::vector<double> values;
  for (std::size_t i = 0; i < n; ++i) {
    values.clear();
    for (const auto* s : seeds) {
      if (s->last()[i]) values.push_back(*s->last()[i]);
      if (s->min()[i] && (!e.lo[i] || *s->min()[i] < *e.lo[i])) e.lo[i] = s->min()[i];
      if (s->max()[i] && (!e.hi[i] || *s->max()[i] > *e.hi[i])) e.hi[i] = s->max()[i];
    }
    if (values.empty()) continue;
    std::sort(values.begin(), values.end());
    const std::size_t m = values.size() / 2;
    e.median[i] = values.size() % 2 ? values[m] : 0.5 * (values[m - 1] + values[m]);
  }
  return e;
}

namespace {

// Okabe-Ito, in the order the plot script has always used; black last.
const std::vector<std::string> kPalette = {"#0072B2", "#E69F00", "#009E73", "#D55E00",
                                           "#56B4E9", "#CC79A7", "#F0E442", "#000000"};
const std::string kNoneColour = "#dddddd";  // a record without a mode, a sample without a winner
const std::string kNone = "(none)";
// The operator modes read as what they mean: idle neutral, active blue, saturated vermillion (a warning).
const std::vector<std::pair<std::string, std::string>> kModeColours = {
    {"IDLE", "#bbbbbb"}, {"ACTIVE", "#0072B2"}, {"SATURATED", "#D55E00"}};

/** @p x at 7 significant digits, so the file stays small and its bytes do not hang on the last bits. */
json number(std::optional<double> x) {
  if (!x || !std::isfinite(*x)) return nullptr;
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.7g", *x);
  return std::strtod(buf, nullptr);
}

json numbers(const std::vector<std::optional<double>>& xs, double scale = 1.0) {
  json a = json::array();
  for (const auto& x : xs) a.push_back(number(x ? std::optional<double>(*x * scale) : std::nullopt));
  return a;
}

// --- reading one run --------------------------------------------------------

struct StateSeries {  // a piecewise-constant named state: its change points
  std::vector<double> times;
  std::vector<std::string> values;
  void add(double t, const std::string& v) {
    if (values.empty() || values.back() != v) {
      times.push_back(t);
      values.push_back(v);
    }
  }
};

struct AgentLog {
  std::string name;
  StateSeries modes;
  std::size_t records{0};
};

struct SupervisorLog {
  StateSeries regimes;
  std::size_t records{0};
  std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> parameters;  // name -> (t, value)
};

// What is asked of one run's reader.
struct RunAsk {
  std::vector<std::string> numeric;  // trajectory columns to reduce
  bool rasters{false};               // winners and modes (the group's first seed)
  bool supervisor{false};
  bool varies{false};                // say which columns change (the default overlay's disturbances)
};

struct RunRead {
  std::vector<std::string> header;
  std::map<std::string, ColumnReduction> reduced;
  std::map<std::string, StateSeries> winners;  // mv -> changes
  std::set<std::string> varying;
  std::vector<AgentLog> agents;
  std::optional<SupervisorLog> supervisor;
  std::size_t rows{0};
  double last_t{0};
  std::vector<std::string> notes;  // what a killed run's files drop
};

std::string first_line(const fs::path& file) {
  if (compression_of(file) == Compression::none) {
    std::ifstream in(file, std::ios::binary);
    std::string line;
    std::getline(in, line);
    return line;
  }
  const DecodedText d = read_output(file);
  return d.text.substr(0, d.text.find('\n'));
}

bool parse_double(std::string_view s, double& out) {
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

// The fields of one trajectory line at the ascending indices @p want.
void fields_at(std::string_view line, const std::vector<std::size_t>& want, std::vector<std::string_view>& out,
               std::vector<std::string>& unquoted) {
  out.assign(want.size(), std::string_view());
  if (line.find('"') != std::string_view::npos) {  // a quoted field: the careful split
    unquoted = csv_split(std::string(line));
    for (std::size_t k = 0; k < want.size(); ++k)
      if (want[k] < unquoted.size()) out[k] = unquoted[want[k]];
    return;
  }
  std::size_t field = 0, pos = 0, k = 0;
  while (k < want.size()) {
    const char* comma = static_cast<const char*>(std::memchr(line.data() + pos, ',', line.size() - pos));
    const std::size_t end = comma ? static_cast<std::size_t>(comma - line.data()) : line.size();
    if (field == want[k]) out[k++] = line.substr(pos, end - pos);
    if (!comma) break;
    pos = end + 1;
    ++field;
  }
}

double record_time(const json& record, const fs::path& file, std::size_t line) {
  if (!record.contains("t")) return 0.0;
  const json& t = record.at("t");
  if (!t.is_number())
    throw ConfigError(fmt::format("{}:{}: t: expected a number, got {}", file.string(), line, t.dump()));
  return t.get<double>();
}

// Every record of a log, parsed (the check before has refused lines that do not parse).
template <typename F>
void each_record(const fs::path& file, const DecodedText& d, F&& f) {
  std::size_t pos = 0, line = 0;
  while (pos < d.text.size()) {
    const std::size_t eol = std::min(d.text.find('\n', pos), d.text.size());
    ++line;
    const std::string_view l(d.text.data() + pos, eol - pos);
    pos = eol + 1;
    if (l.find_first_not_of(" \t\r") == std::string_view::npos) continue;
    json record;
    try {
      record = sdk::parse_bounded_json(l);
    } catch (const std::exception& e) {
      throw ConfigError(fmt::format("{}:{}: not a JSON line: {}", file.string(), line, e.what()));
    }
    if (!record.is_object())
      throw ConfigError(fmt::format("{}:{}: expected a JSON object, got {}", file.string(), line, record.type_name()));
    f(record, line);
  }
}

AgentLog read_agent(const std::string& name, const fs::path& file, const DecodedText& d) {
  AgentLog a;
  a.name = name;
  each_record(file, d, [&](const json& r, std::size_t line) {
    const double t = record_time(r, file, line);
    std::string mode = kNone;
    if (r.contains("mode") && !r.at("mode").is_null()) {
      if (!r.at("mode").is_string())
        throw ConfigError(fmt::format("{}:{}: mode: expected a string, got {}", file.string(), line, r.at("mode").dump()));
      mode = r.at("mode").get<std::string>();
      if (mode.empty()) mode = kNone;
    }
    a.modes.add(t, mode);
    ++a.records;
  });
  return a;
}

SupervisorLog read_supervisor(const fs::path& file, const DecodedText& d) {
  SupervisorLog s;
  each_record(file, d, [&](const json& r, std::size_t line) {
    const double t = record_time(r, file, line);
    const json regime = r.value("regime", json());
    s.regimes.add(t, regime.is_null() || regime == "" ? kNone : (regime.is_string() ? regime.get<std::string>() : regime.dump()));
    ++s.records;
    if (r.contains("parameters") && r.at("parameters").is_object())
      for (const auto& [name, v] : r.at("parameters").items())
        if (v.is_number()) {
          auto& [ts, vs] = s.parameters[name];
          ts.push_back(t);
          vs.push_back(v.get<double>());
        }
  });
  return s;
}

void reduce_trajectory(const fs::path& file, const DecodedText& d, const RunAsk& ask, double t_from, double t_to,
                       std::size_t columns, RunRead& out) {
  const std::string& text = d.text;
  std::size_t pos = text.find('\n');
  if (pos == std::string::npos) throw ConfigError(fmt::format("{}:1:1: not a trajectory (no header line)", file.string()));
  out.header = csv_split(text.substr(0, pos));
  if (out.header.empty() || out.header[0] != "t")
    throw ConfigError(fmt::format("{}:1:1: not a trajectory (the first column is not 't')", file.string()));
  ++pos;
  // The columns read, in header order: (index, what for).
  struct Wanted {
    std::size_t index;
    ColumnReduction* reduced{nullptr};
    StateSeries* winner{nullptr};
    bool watch{false};  // for varies
  };
  std::vector<Wanted> wanted;
  for (std::size_t i = 1; i < out.header.size(); ++i) {
    const std::string& name = out.header[i];
    Wanted w{i};
    if (std::find(ask.numeric.begin(), ask.numeric.end(), name) != ask.numeric.end())
      w.reduced = &out.reduced.emplace(name, ColumnReduction(t_from, t_to, columns)).first->second;
    const std::string suffix = "_winner";
    if (ask.rasters && name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
      w.winner = &out.winners[name.substr(0, name.size() - suffix.size())];
    w.watch = ask.varies && w.reduced;
    if (w.reduced || w.winner) wanted.push_back(w);
  }
  std::vector<std::size_t> indices = {0};
  for (const auto& w : wanted) indices.push_back(w.index);
  std::vector<std::string_view> cells;
  std::vector<std::string> unquoted;
  std::vector<std::string> first_values(wanted.size());
  std::vector<bool> seen(wanted.size(), false);
  std::size_t line = 1;
  while (pos < text.size()) {
    const std::size_t eol = std::min(text.find('\n', pos), text.size());
    const std::string_view row(text.data() + pos, eol - pos);
    pos = eol + 1;
    ++line;
    fields_at(row, indices, cells, unquoted);
    double t = 0;
    if (!parse_double(cells[0], t))
      throw ConfigError(
          fmt::format("{}:{}:1: t: expected a number, got {}", file.string(), line, json(std::string(cells[0])).dump()));
    ++out.rows;
    out.last_t = t;
    for (std::size_t k = 0; k < wanted.size(); ++k) {
      const std::string_view cell = cells[k + 1];
      const Wanted& w = wanted[k];
      if (w.reduced) {
        double y = 0;
        if (parse_double(cell, y)) w.reduced->add(t, y);
      }
      if (w.winner) {
        if (w.winner->values.empty() || w.winner->values.back() != (cell.empty() ? std::string_view(kNone) : cell))
          w.winner->add(t, cell.empty() ? kNone : std::string(cell));
      }
      if (w.watch) {
        if (!seen[k]) {
          first_values[k] = std::string(cell);
          seen[k] = true;
        } else if (cell != first_values[k]) {
          out.varying.insert(out.header[w.index]);
        }
      }
    }
  }
}

RunRead read_run(const fs::path& dir, bool complete, const RunAsk& ask, double t_from, double t_to,
                 std::size_t columns) {
  RunRead out;
  bool trajectory = false;
  // Each file is decoded once: by the check, which hands it on here.
  out.notes = check_outputs_readable(
      dir, complete, OutputCheck::every_line, [&](const std::string& rel, const fs::path& file, const DecodedText& d) {
        if (rel == "trajectory.csv") {
          reduce_trajectory(file, d, ask, t_from, t_to, columns, out);
          trajectory = true;
        } else if (ask.rasters && rel.rfind("agents/", 0) == 0 && rel.size() > 13 &&
                   rel.find('/', 7) == std::string::npos && rel.compare(rel.size() - 6, 6, ".jsonl") == 0) {
          out.agents.push_back(read_agent(rel.substr(7, rel.size() - 13), file, d));
        } else if (ask.supervisor && rel == "supervisor.jsonl") {
          out.supervisor = read_supervisor(file, d);
        }
      });
  if (!trajectory) throw ConfigError(fmt::format("{}: run directory without trajectory.csv", dir.string()));
  return out;
}

// --- the figure set ---------------------------------------------------------

struct Run {
  fs::path dir;
  json manifest;
  std::string label;
  json seed;
  bool complete{false};
};

struct Group {
  std::string name;
  std::vector<std::size_t> runs;  // indices into the runs, by seed
  bool stand_in{false};
};

bool uses_stand_in(const json& manifest) {
  for (const auto& p : manifest.value("plugins", json::array()))
    if (p.is_object() && p.value("plugin", std::string()) == "emulated" &&
        p.value("role", std::string()).rfind("llm:", 0) == 0)
      return true;
  return false;
}

double duration_s(const Run& run) {
  const json& config = run.manifest.at("config");
  if (config.contains("duration")) {
    const json& v = config.at("duration");
    if (v.is_number()) return v.get<double>();
    if (v.is_string())
      if (const auto s = sdk::duration_text_seconds(v.get<std::string>())) return *s;
  }
  throw ConfigError(fmt::format("{}: config.duration: expected a duration", (run.dir / "manifest.json").string()));
}

std::string file_part(const std::string& label) {
  std::string s;
  for (char c : label) s += (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-') ? c : '_';
  std::string squeezed;
  for (char c : s)
    if (!(c == '_' && !squeezed.empty() && squeezed.back() == '_')) squeezed += c;
  while (!squeezed.empty() && squeezed.front() == '_') squeezed.erase(0, 1);
  while (!squeezed.empty() && squeezed.back() == '_') squeezed.pop_back();
  return squeezed.empty() ? "run" : squeezed;
}

std::string units_of(const std::string& ylabel) {
  const auto a = ylabel.find('['), b = ylabel.rfind(']');
  return a != std::string::npos && b != std::string::npos && b > a ? ylabel.substr(a + 1, b - a - 1) : "";
}

// The overlay's panels: --signals, the scenario's, or the default by roles.
json overlay_spec(const FigureDataRequest& request, const std::vector<Run>& runs, const std::vector<std::string>& header,
                  std::vector<std::string>& maybe_still, std::vector<std::string>& warnings) {
  const json& manifest = runs.front().manifest;
  const std::string scenario = manifest.value("scenario", std::string());
  if (!request.signals.empty()) {
    json panels = json::array();
    std::string names;
    for (const auto& s : request.signals) {
      panels.push_back({{"signals", {s}}, {"title", s}, {"ylabel", s}});
      names += (names.empty() ? "" : ", ") + s;
    }
    return {{"title", scenario + ": " + names}, {"panels", panels}};
  }
  const json spec = manifest.at("config").value("figures", json());
  for (std::size_t i = 1; i < runs.size(); ++i)
    if (runs[i].manifest.at("config").value("figures", json()) != spec)
      warnings.push_back(fmt::format("run {} declares other figures than run {}; drawing those of {}", runs[i].label,
                                     runs.front().label, runs.front().label));
  if (spec.is_object() && spec.contains("overlay") && spec.at("overlay").value("panels", json::array()).size() > 0) {
    json o = spec.at("overlay");
    if (!o.contains("title")) o["title"] = scenario + ": overlay";
    return o;
  }
  // By the signals' roles: each state with the setpoints its agents hold it
  // to, the actuators' inputs, the disturbances that move.
  const json& config = manifest.at("config");
  auto in_header = [&](const std::string& s) { return std::find(header.begin(), header.end(), s) != header.end(); };
  json panels = json::array();
  // Each object held in a local: a range over a temporary's items() would outlive it.
  const json initial = manifest.value("initial_state", json::object());
  const json actuators = config.value("actuators", json::object());
  const json disturbances = config.value("disturbances", json::object());
  const json agents = config.value("agents", json::array());
  for (const auto& [state, v] : initial.items()) {
    (void)v;
    if (!in_header(state)) continue;
    json signals = {state};
    for (const auto& agent : agents) {
      if (!agent.is_object()) continue;
      const json params = agent.value("params", json::object());
      if (!params.is_object() || params.value("cv", json()) != state) continue;
      const json sp = params.value("sp", json());
      if (sp.is_string() && in_header(sp.get<std::string>()) &&
          std::find(signals.begin(), signals.end(), sp) == signals.end())
        signals.push_back(sp);
    }
    panels.push_back({{"signals", signals}, {"title", state + " (state)"}, {"ylabel", state}});
  }
  json inputs = json::array();
  for (const auto& [mv, v] : actuators.items()) {
    (void)v;
    if (in_header(mv)) inputs.push_back(mv);
  }
  if (!inputs.empty()) panels.push_back({{"signals", inputs}, {"title", "inputs (MVs)"}, {"ylabel", "command"}});
  json moving = json::array();
  for (const auto& [d, v] : disturbances.items()) {
    (void)v;
    if (in_header(d)) {
      moving.push_back(d);
      maybe_still.push_back(d);
    }
  }
  if (!moving.empty()) panels.push_back({{"signals", moving}, {"title", "disturbances"}, {"ylabel", "value"}});
  return {{"title", scenario + ": signals by role (the scenario declares no figures)"}, {"panels", panels}};
}

json states_json(const std::vector<std::pair<std::string, std::string>>& states) {
  json a = json::array();
  for (const auto& [name, colour] : states) a.push_back({{"name", name}, {"colour", colour}});
  return a;
}

std::size_t index_of(const std::vector<std::pair<std::string, std::string>>& states, const std::string& name) {
  for (std::size_t i = 0; i < states.size(); ++i)
    if (states[i].first == name) return i;
  return states.size();
}

// Named states in sorted order with the palette's colours; "(none)" last in grey.
std::vector<std::pair<std::string, std::string>> sorted_states(const std::set<std::string>& names) {
  std::vector<std::pair<std::string, std::string>> out;
  std::size_t i = 0;
  for (const auto& n : names)
    if (n != kNone) out.push_back({n, kPalette[i++ % kPalette.size()]});
  if (names.count(kNone)) out.push_back({kNone, kNoneColour});
  return out;
}

std::vector<std::pair<std::string, std::string>> mode_states(const std::set<std::string>& names) {
  std::vector<std::pair<std::string, std::string>> out;
  std::vector<std::string> fixed;
  for (const auto& [n, c] : kModeColours) fixed.push_back(c);
  for (const auto& n : names)  // sorted, as the legend has always shown them
    for (const auto& [m, c] : kModeColours)
      if (n == m) out.push_back({n, c});
  std::vector<std::string> spare;
  for (const auto& c : kPalette)
    if (std::find(fixed.begin(), fixed.end(), c) == fixed.end()) spare.push_back(c);
  std::size_t i = 0;
  for (const auto& n : names) {
    if (n == kNone || index_of(out, n) < out.size()) continue;
    out.push_back({n, spare[i++ % spare.size()]});
  }
  if (names.count(kNone)) out.push_back({kNone, kNoneColour});
  return out;
}

// A raster row's spans: exact, unless there are more than a few per
// column; then at column resolution (and the row says so).
constexpr std::size_t kSpansPerColumn = 8;
void put_spans(json& row, std::vector<Span> spans, double t_from, double t_to, std::size_t columns);

json spans_json(const std::vector<Span>& spans) {
  json a = json::array();
  for (const auto& s : spans) a.push_back({number(s.t0 / 3600.0), number(s.t1 / 3600.0), s.state});
  return a;
}

void put_spans(json& row, std::vector<Span> spans, double t_from, double t_to, std::size_t columns) {
  const bool many = spans.size() > kSpansPerColumn * columns;
  if (many) spans = spans_at_columns(spans, t_from, t_to, columns);
  row["decimated"] = many;
  row["spans"] = spans_json(spans);
}

json times_json(const ColumnReduction& r) {
  json t = json::array();
  for (std::size_t i = 0; i < r.columns(); ++i) t.push_back(number(r.centre(i) / 3600.0));
  return t;
}

}  // namespace

nlohmann::json figure_data(const FigureDataRequest& request) {
  if (request.runs.empty()) throw ConfigError("plot: no run directory given");
  std::vector<Run> runs;
  for (std::size_t i = 0; i < request.runs.size(); ++i) {
    Run r;
    r.dir = request.runs[i];
    r.manifest = read_manifest(r.dir / "manifest.json");
    r.complete = r.manifest.value("status", std::string()) == "complete";
    r.seed = r.manifest.value("seed", json());
    r.label = i < request.labels.size() ? request.labels[i]
                                        : r.manifest.value("architecture", std::string());
    if (r.label.empty()) r.label = r.dir.filename().string();
    runs.push_back(std::move(r));
  }
  // Groups: runs of one label, by seed; a seed a group already has starts another.
  std::vector<Group> groups;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    for (int copy = 1;; ++copy) {
      const std::string name = copy == 1 ? runs[i].label : fmt::format("{} ({})", runs[i].label, copy);
      auto g = std::find_if(groups.begin(), groups.end(), [&](const Group& x) { return x.name == name; });
      if (g == groups.end()) {
        groups.push_back({name, {i}, uses_stand_in(runs[i].manifest)});
        break;
      }
      if (std::none_of(g->runs.begin(), g->runs.end(), [&](std::size_t j) { return runs[j].seed == runs[i].seed; })) {
        g->runs.push_back(i);
        g->stand_in = g->stand_in || uses_stand_in(runs[i].manifest);
        break;
      }
    }
  }
  for (auto& g : groups)
    std::stable_sort(g.runs.begin(), g.runs.end(), [&](std::size_t a, std::size_t b) {
      const json &x = runs[a].seed, &y = runs[b].seed;
      if (x.is_number() && y.is_number()) return x.get<double>() < y.get<double>();
      return false;
    });
  for (auto& g : groups)
    for (auto i : g.runs) runs[i].label = g.name;

  // The window.
  double end_s = 0;
  for (const auto& r : runs) end_s = std::max(end_s, duration_s(r));
  const double t_from = request.from_s.value_or(0.0);
  const double t_to = request.to_s ? std::min(*request.to_s, end_s) : end_s;
  if (!(t_from < t_to))
    throw ConfigError(fmt::format("--from {} s is not before the end of the window, {} s", t_from, t_to));
  const std::size_t columns = std::max<std::size_t>(request.columns, 1);

  // The overlay, from the first run's header.
  const fs::path first_trajectory = find_output(runs.front().dir, "trajectory.csv");
  const std::vector<std::string> header = csv_split(first_line(first_trajectory));
  for (const auto& s : request.signals)
    if (std::find(header.begin(), header.end(), s) == header.end() || s == "t") {
      std::string cols;
      for (std::size_t i = 1; i < header.size(); ++i) cols += (cols.empty() ? "" : ", ") + header[i];
      throw ConfigError(fmt::format("--signals: '{}' is no column of run {}'s trajectory; its columns: {}", s,
                                    runs.front().label, cols));
    }
  std::vector<std::string> maybe_still, warnings, missing;
  json overlay = overlay_spec(request, runs, header, maybe_still, warnings);
  std::vector<std::string> numeric;
  auto want = [&](const std::string& s) {
    if (std::find(numeric.begin(), numeric.end(), s) == numeric.end()) numeric.push_back(s);
  };
  for (const auto& panel : overlay.at("panels")) {
    for (const auto& s : panel.at("signals")) want(s.get<std::string>());
    for (const auto& line : panel.value("lines", json::array()))
      if (line.contains("signal")) want(line.at("signal").get<std::string>());
  }

  // Read every run, in parallel; each result has its slot, so the output
  // does not depend on which thread read what.
  std::vector<RunAsk> asks(runs.size());
  for (const auto& g : groups)
    for (std::size_t k = 0; k < g.runs.size(); ++k) {
      RunAsk& a = asks[g.runs[k]];
      a.numeric = numeric;
      a.rasters = k == 0;
      a.supervisor = true;
      a.varies = g.runs[k] == 0 && !maybe_still.empty();
    }
  std::vector<RunRead> read(runs.size());
  std::vector<std::exception_ptr> errors(runs.size());
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i; (i = next++) < runs.size();) {
      try {
        read[i] = read_run(runs[i].dir, runs[i].complete, asks[i], t_from, t_to, columns);
      } catch (...) {
        errors[i] = std::current_exception();
      }
    }
  };
  unsigned threads = request.threads ? request.threads : std::max(1u, std::thread::hardware_concurrency());
  threads = static_cast<unsigned>(std::min<std::size_t>(threads, runs.size()));
  std::vector<std::thread> pool;
  for (unsigned k = 1; k < threads; ++k) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (errors[i]) std::rethrow_exception(errors[i]);
    for (const auto& note : read[i].notes)
      host_logger().warn("{} (the run is '{}'): drawn up to its last whole line",
                         note, runs[i].manifest.value("status", std::string()));
  }
  for (const auto& w : warnings) host_logger().warn("{}", w);

  json data;
  data["format"] = "arcmas-figure-data";
  data["version"] = 1;
  data["columns"] = columns;
  data["decimation"] = "each series is reduced to per-column min, max and last value over equal time buckets";
  data["t_from_h"] = number(t_from / 3600.0);
  data["t_to_h"] = number(t_to / 3600.0);
  json groups_json = json::array();
  std::vector<std::string> stand_ins;
  for (const auto& g : groups) {
    json rs = json::array();
    for (auto i : g.runs) {
      fs::path shown = runs[i].dir;
      if (!request.relative_to.empty()) {
        std::error_code ec;
        const fs::path rel = fs::proximate(runs[i].dir, request.relative_to, ec);
        if (!ec) shown = rel;
      }
      rs.push_back({{"seed", runs[i].seed}, {"dir", shown.generic_string()}, {"rows", read[i].rows},
                    {"status", runs[i].manifest.value("status", std::string())}});
    }
    groups_json.push_back({{"name", g.name}, {"stand_in", g.stand_in}, {"file_part", file_part(g.name)}, {"runs", rs}});
    if (g.stand_in) stand_ins.push_back(g.name);
  }
  data["groups"] = groups_json;
  if (!stand_ins.empty()) {
    std::string list;
    for (const auto& s : stand_ins) list += (list.empty() ? "" : ", ") + s;
    data["note"] = "emulated LLM stand-in (deterministic rules, not a language model) in: " + list;
  }
  json figures = json::array();

  // The overlay.
  {
    const ColumnReduction axis(t_from, t_to, columns);
    const json t = times_json(axis);
    json panels = json::array();
    for (const auto& spec : overlay.at("panels")) {
      json signals = json::array();
      for (const auto& s : spec.at("signals")) {
        const std::string name = s.get<std::string>();
        // The default overlay's disturbances: only those that move in the first run.
        if (std::find(maybe_still.begin(), maybe_still.end(), name) != maybe_still.end() && !read[0].varying.count(name))
          continue;
        signals.push_back(name);
      }
      if (signals.empty()) continue;
      json panel;
      panel["title"] = spec.at("title");
      panel["signals"] = signals;
      panel["ylabel"] = spec.value("ylabel", std::string());
      panel["unit"] = units_of(spec.value("ylabel", std::string()));
      json limits = json::array(), regions = json::array(), series = json::array();
      for (const auto& line : spec.value("lines", json::array()))
        if (line.contains("value"))
          limits.push_back({{"y", line.at("value")}, {"label", line.value("label", std::string())}});
      for (const auto& region : spec.value("regions", json::array())) regions.push_back(region);
      for (const auto& g : groups) {
        for (const auto& s : signals) {
          const std::string name = s.get<std::string>();
          std::vector<const ColumnReduction*> seeds;
          for (auto i : g.runs) {
            const auto it = read[i].reduced.find(name);
            if (it == read[i].reduced.end()) {
              missing.push_back(fmt::format("overlay: run {} has no column '{}'", g.name, name));
              continue;
            }
            seeds.push_back(&it->second);
          }
          if (seeds.empty()) continue;
          const std::size_t first = g.runs.front();
          const std::string label = g.name + (signals.size() > 1 ? ": " + name : "");
          const ColumnReduction& f = *seeds.front();
          series.push_back({{"group", g.name}, {"signal", name}, {"label", label}, {"kind", "first_seed"},
                            {"seed", runs[first].seed}, {"rows", read[first].rows}, {"y", numbers(f.last())},
                            {"lo", numbers(f.min())}, {"hi", numbers(f.max())}});
          if (seeds.size() >= 2) {
            const SeedEnvelope e = seed_envelope(seeds);
            series.push_back({{"group", g.name}, {"signal", name}, {"label", label + " (seed median)"},
                              {"kind", "seed_median"}, {"seeds", seeds.size()}, {"y", numbers(e.median)},
                              {"lo", numbers(e.lo)}, {"hi", numbers(e.hi)}});
          }
        }
      }
      for (const auto& line : spec.value("lines", json::array())) {
        if (!line.contains("signal")) continue;
        const std::string name = line.at("signal").get<std::string>();
        const std::size_t first = groups.front().runs.front();
        const auto it = read[first].reduced.find(name);
        if (it == read[first].reduced.end()) {
          missing.push_back(fmt::format("overlay: reference line '{}' is no column of run {}", name, runs[first].label));
          continue;
        }
        series.push_back({{"group", groups.front().name}, {"signal", name}, {"label", line.value("label", name)},
                          {"kind", "reference"}, {"seed", runs[first].seed}, {"y", numbers(it->second.last())},
                          {"lo", numbers(it->second.min())}, {"hi", numbers(it->second.max())}});
      }
      panel["limits"] = limits;
      panel["regions"] = regions;
      panel["t"] = t;
      panel["series"] = series;
      panels.push_back(panel);
    }
    if (panels.empty())
      missing.push_back("overlay: the scenario declares no figures: overlay: panels");
    else
      figures.push_back({{"name", "overlay"}, {"title", overlay.value("title", std::string())}, {"kind", "series"},
                         {"panels", panels}});
  }

  // Agent modes: one row per agent of each group's first seed, in the
  // order the config declares them.
  {
    std::set<std::string> names;
    for (const auto& g : groups)
      for (const auto& a : read[g.runs.front()].agents)
        for (const auto& m : a.modes.values) names.insert(m);
    const auto states = mode_states(names);
    json rows = json::array();
    for (const auto& g : groups) {
      const std::size_t first = g.runs.front();
      const RunRead& r = read[first];
      if (r.agents.empty()) {
        missing.push_back(fmt::format("modes: run {} has no agents/*.jsonl", g.name));
        continue;
      }
      std::vector<const AgentLog*> ordered;
      for (const auto& agent : runs[first].manifest.at("config").value("agents", json::array()))
        if (agent.is_object())
          for (const auto& a : r.agents)
            if (a.name == agent.value("name", std::string()) &&
                std::find(ordered.begin(), ordered.end(), &a) == ordered.end())
              ordered.push_back(&a);
      for (const auto& a : r.agents)
        if (std::find(ordered.begin(), ordered.end(), &a) == ordered.end()) ordered.push_back(&a);
      for (const auto* a : ordered) {
        std::vector<std::size_t> ids;
        for (const auto& m : a->modes.values) ids.push_back(index_of(states, m));
        json row = {{"group", g.name}, {"label", g.name + ": " + a->name}, {"agent", a->name}, {"records", a->records}};
        put_spans(row, spans_of(a->modes.times, ids, r.last_t, t_from, t_to), t_from, t_to, columns);
        rows.push_back(row);
      }
    }
    if (!rows.empty())
      figures.push_back({{"name", "modes"}, {"title", "agent modes"}, {"kind", "raster"}, {"states", states_json(states)},
                         {"rows", rows}});
  }

  // Selector winners: a panel per MV (the first run's <mv>_winner columns), a row per group.
  {
    std::vector<std::string> mvs;
    const std::string suffix = "_winner";
    for (const auto& h : header)
      if (h.size() > suffix.size() && h.compare(h.size() - suffix.size(), suffix.size(), suffix) == 0)
        mvs.push_back(h.substr(0, h.size() - suffix.size()));
    if (mvs.empty()) missing.push_back("winners: no <mv>_winner column in the trajectory");
    std::set<std::string> names;
    for (const auto& g : groups)
      for (const auto& [mv, s] : read[g.runs.front()].winners)
        if (std::find(mvs.begin(), mvs.end(), mv) != mvs.end())
          for (const auto& v : s.values) names.insert(v);
    const auto states = sorted_states(names);
    json rows = json::array();
    for (const auto& mv : mvs)
      for (const auto& g : groups) {
        const RunRead& r = read[g.runs.front()];
        const auto it = r.winners.find(mv);
        if (it == r.winners.end()) {
          missing.push_back(fmt::format("winners: run {} has no column '{}_winner'", g.name, mv));
          continue;
        }
        std::vector<std::size_t> ids;
        for (const auto& v : it->second.values) ids.push_back(index_of(states, v));
        json row = {{"group", g.name}, {"panel", mv}, {"label", g.name + ": " + mv}, {"records", r.rows}};
        put_spans(row, spans_of(it->second.times, ids, r.last_t, t_from, t_to), t_from, t_to, columns);
        rows.push_back(row);
      }
    if (!rows.empty())
      figures.push_back({{"name", "winners"}, {"title", "selector winners per MV"}, {"kind", "raster"},
                         {"states", states_json(states)}, {"rows", rows}});
  }

  // The supervisor: its regime (each group's first seed) and each parameter
  // it set (every seed: the first one's line and the seed envelope).
  {
    std::set<std::string> names, parameters;
    for (const auto& g : groups)
      for (auto i : g.runs)
        if (read[i].supervisor) {
          for (const auto& v : read[i].supervisor->regimes.values)
            if (i == g.runs.front()) names.insert(v);
          for (const auto& [p, ignored] : read[i].supervisor->parameters) parameters.insert(p);
        }
    const auto states = sorted_states(names);
    json rows = json::array();
    for (const auto& g : groups) {
      const RunRead& r = read[g.runs.front()];
      if (!r.supervisor) {
        missing.push_back(fmt::format("supervisor: run {} has no supervisor.jsonl", g.name));
        continue;
      }
      std::vector<std::size_t> ids;
      for (const auto& v : r.supervisor->regimes.values) ids.push_back(index_of(states, v));
      json row = {{"group", g.name}, {"label", g.name + ": regime"}, {"records", r.supervisor->records}};
      put_spans(row, spans_of(r.supervisor->regimes.times, ids, r.last_t, t_from, t_to), t_from, t_to, columns);
      rows.push_back(row);
    }
    if (!rows.empty()) {
      figures.push_back({{"name", "supervisor_regime"}, {"title", "supervisor regime"}, {"kind", "raster"},
                         {"states", states_json(states)}, {"rows", rows}});
      const ColumnReduction axis(t_from, t_to, columns);
      json panels = json::array();
      for (const auto& p : parameters) {
        json series = json::array();
        for (const auto& g : groups) {
          std::vector<ColumnReduction> reduced;
          std::size_t records = 0;
          for (auto i : g.runs) {
            if (!read[i].supervisor) continue;
            const auto it = read[i].supervisor->parameters.find(p);
            if (it == read[i].supervisor->parameters.end()) continue;
            if (reduced.empty()) records = it->second.first.size();
            reduced.push_back(reduce_steps(it->second.first, it->second.second, t_from, t_to, columns, read[i].last_t));
          }
          if (reduced.empty()) continue;
          const ColumnReduction& f = reduced.front();
          series.push_back({{"group", g.name}, {"signal", p}, {"label", g.name}, {"kind", "first_seed"},
                            {"seed", runs[g.runs.front()].seed}, {"rows", records}, {"y", numbers(f.last())},
                            {"lo", numbers(f.min())}, {"hi", numbers(f.max())}});
          if (reduced.size() >= 2) {
            std::vector<const ColumnReduction*> seeds;
            for (const auto& x : reduced) seeds.push_back(&x);
            const SeedEnvelope e = seed_envelope(seeds);
            series.push_back({{"group", g.name}, {"signal", p}, {"label", g.name + " (seed median)"},
                              {"kind", "seed_median"}, {"seeds", seeds.size()}, {"y", numbers(e.median)},
                              {"lo", numbers(e.lo)}, {"hi", numbers(e.hi)}});
          }
        }
        panels.push_back({{"title", p}, {"signal", p}, {"unit", ""}, {"limits", json::array()}, {"t", times_json(axis)},
                          {"series", series}});
      }
      if (!panels.empty())
        figures.push_back({{"name", "supervisor_parameters"}, {"title", "supervisor parameters"}, {"kind", "series"},
                           {"panels", panels}});
    }
  }
  data["figures"] = figures;
  data["missing"] = missing;
  return data;
}

nlohmann::json figure_layout(const fs::path& run_dir, std::size_t columns) {
  Run run;
  run.dir = run_dir;
  run.manifest = read_manifest(run_dir / "manifest.json");
  run.seed = run.manifest.value("seed", json());
  run.label = run.manifest.value("architecture", std::string());
  if (run.label.empty()) run.label = run_dir.filename().string();
  const fs::path trajectory = find_output(run_dir, "trajectory.csv");
  if (trajectory.empty()) throw ConfigError(fmt::format("{}: no trajectory.csv yet", run_dir.string()));
  // A running run's header may not be flushed whole yet.
  std::string line;
  if (compression_of(trajectory) == Compression::none) {
    std::ifstream in(trajectory, std::ios::binary);
    if (!std::getline(in, line) || in.eof()) line.clear();
  } else {
    line = first_line(trajectory);
  }
  const std::vector<std::string> header = line.empty() ? std::vector<std::string>() : csv_split(line);
  if (header.empty() || header[0] != "t")
    throw ConfigError(fmt::format("{}: no trajectory header yet", trajectory.string()));
  const double end_s = duration_s(run);
  if (!(end_s > 0)) throw ConfigError(fmt::format("{}: config.duration: not positive", (run_dir / "manifest.json").string()));

  std::vector<std::string> maybe_still, warnings;
  const json overlay = overlay_spec(FigureDataRequest{}, {run}, header, maybe_still, warnings);
  json panels = json::array();
  for (const auto& spec : overlay.at("panels")) {
    json limits = json::array(), references = json::array(), moving = json::array();
    for (const auto& l : spec.value("lines", json::array())) {
      if (l.contains("value")) limits.push_back({{"y", l.at("value")}, {"label", l.value("label", std::string())}});
      if (l.contains("signal")) {
        const std::string name = l.at("signal").get<std::string>();
        references.push_back({{"signal", name}, {"label", l.value("label", name)}});
      }
    }
    for (const auto& s : spec.at("signals"))
      if (std::find(maybe_still.begin(), maybe_still.end(), s.get<std::string>()) != maybe_still.end())
        moving.push_back(s);
    panels.push_back({{"title", spec.at("title")}, {"signals", spec.at("signals")},
                      {"ylabel", spec.value("ylabel", std::string())},
                      {"unit", units_of(spec.value("ylabel", std::string()))}, {"limits", limits},
                      {"regions", spec.value("regions", json::array())}, {"references", references},
                      {"moving_only", moving}});
  }
  json agents = json::array();
  for (const auto& a : run.manifest.at("config").value("agents", json::array()))
    if (a.is_object() && a.contains("name") && a.at("name").is_string()) agents.push_back(a.at("name"));
  json winners = json::array();
  const std::string suffix = "_winner";
  for (const auto& h : header)
    if (h.size() > suffix.size() && h.compare(h.size() - suffix.size(), suffix.size(), suffix) == 0)
      winners.push_back(h.substr(0, h.size() - suffix.size()));
  json modes = json::array();
  for (const auto& [name, colour] : kModeColours) modes.push_back({name, colour});
  return {{"format", "arcmas-figure-layout"},
          {"version", 1},
          {"columns", std::max<std::size_t>(columns, 1)},
          {"t_from_h", 0.0},
          {"t_to_h", number(end_s / 3600.0)},
          {"t_to_s", end_s},
          {"group", run.label},
          {"seed", run.seed},
          {"stand_in", uses_stand_in(run.manifest)},
          {"overlay", {{"title", overlay.value("title", std::string())}, {"panels", panels}}},
          {"agents", agents},
          {"winners", winners},
          {"header", header},
          {"mode_colours", modes},
          {"palette", kPalette},
          {"none", kNone},
          {"none_colour", kNoneColour}};
}

std::string figure_data_text(const nlohmann::json& data) { return data.dump() + "\n"; }

}  // namespace arcmas
