#include "report/run_diff.hpp"

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include <fmt/format.h>

#include "base/errors.hpp"
#include "config/document.hpp"
#include "codec/output_file.hpp"
#include "output/csv_field.hpp"

namespace arcmas {

namespace {

namespace fs = std::filesystem;

/** The JSON object in @p file (a manifest, metrics.json). */
nlohmann::json read_json(const fs::path& file) {
  const std::string text = read_text_file(file);
  auto j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) throw ConfigError(fmt::format("{}:1:1: not JSON", file.string()));
  if (!j.is_object())
    throw ConfigError(fmt::format("{}:1:1: expected a JSON object, got {}", file.string(), j.type_name()));
  return j;
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};

std::vector<std::string> split(const std::string& line) { return csv_split(line); }

Csv read_csv(const fs::path& file) {
  Csv c;
  // Plain or compressed; a killed run's torn last line (or block) is not a row.
  std::string text;
  try {
    text = read_output(file).text;
  } catch (const std::exception& e) {
    throw ConfigError(e.what());
  }
  std::istringstream lines(text);
  std::string line;
  if (!std::getline(lines, line)) throw ConfigError(fmt::format("{}:1:1: empty trajectory", file.string()));
  c.header = split(line);
  while (std::getline(lines, line)) c.rows.push_back(split(line));
  return c;
}

std::optional<double> number(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size()) return std::nullopt;
  return v;
}

std::vector<nlohmann::json> read_records(const fs::path& file) {
  std::vector<nlohmann::json> out;
  if (file.empty()) return out;
  std::istringstream in(read_output(file).text);  // plain or compressed
  std::string line;
  for (std::size_t n = 1; std::getline(in, line); ++n) {
    auto j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded()) break;  // a torn last line
    // A record is an object with its time in "t", as the run wrote it.
    if (!j.is_object())
      throw ConfigError(fmt::format("{}:{}: expected a JSON object, got {}", file.string(), n, j.type_name()));
    if (j.contains("t") && !j["t"].is_number())
      throw ConfigError(fmt::format("{}:{}: t: expected a number, got {}", file.string(), n, j["t"].dump()));
    out.push_back(std::move(j));
  }
  return out;
}

nlohmann::json field(const nlohmann::json& r, const std::string& name) {
  if (name == "proposal") return r.value("u", nlohmann::json());
  if (name == "mode") return r.value("mode", nlohmann::json());
  if (name == "rationale")
    return r.contains("detail") && r["detail"].is_object() ? r["detail"].value("rationale", nlohmann::json())
                                                           : nlohmann::json();
  return r;
}

void check_run(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw ConfigError(fmt::format("{}: not a run directory", dir.string()));
  if (!fs::exists(dir / "manifest.json"))
    throw ConfigError(fmt::format("{}: cannot open file", (dir / "manifest.json").string()));
}

std::string fmt_t(double t) { return fmt::format("{:g}", t); }

}  // namespace

RunDiff diff_runs(const RunDiffRequest& req) {
  check_run(req.a);
  check_run(req.b);
  RunDiff d;
  const auto ma = read_json(req.a / "manifest.json"), mb = read_json(req.b / "manifest.json");
  d.config_patch = nlohmann::json::diff(ma.value("config", nlohmann::json::object()),
                                        mb.value("config", nlohmann::json::object()));

  const fs::path ca = find_output(req.a, "trajectory.csv"), cb = find_output(req.b, "trajectory.csv");
  const Csv ta = read_csv(ca.empty() ? req.a / "trajectory.csv" : ca), tb = read_csv(cb.empty() ? req.b / "trajectory.csv" : cb);
  std::vector<std::string> signals = req.signals;
  if (signals.empty())
    for (const auto& h : ta.header)
      if (h != "t" && std::find(tb.header.begin(), tb.header.end(), h) != tb.header.end()) signals.push_back(h);
  std::vector<std::pair<std::size_t, std::size_t>> cols;
  for (const auto& s : signals) {
    const auto ia = std::find(ta.header.begin(), ta.header.end(), s);
    const auto ib = std::find(tb.header.begin(), tb.header.end(), s);
    if (ia == ta.header.end() || ib == tb.header.end())
      throw ConfigError(fmt::format("--signals: '{}' is not a column of {}", s,
                                    ((ia == ta.header.end() ? req.a : req.b) / "trajectory.csv").string()));
    cols.emplace_back(ia - ta.header.begin(), ib - tb.header.begin());
  }
  const std::size_t n = std::min(ta.rows.size(), tb.rows.size());
  for (std::size_t r = 0; r < n && !d.diverge_t; ++r) {
    const auto& ra = ta.rows[r];
    const auto& rb = tb.rows[r];
    for (std::size_t k = 0; k < cols.size(); ++k) {
      const std::string va = cols[k].first < ra.size() ? ra[cols[k].first] : "";
      const std::string vb = cols[k].second < rb.size() ? rb[cols[k].second] : "";
      if (va == vb) continue;
      const auto xa = number(va), xb = number(vb);
      if (xa && xb && std::fabs(*xa - *xb) <= req.tol) continue;
      if (!d.diverge_t) d.diverge_t = number(ra.empty() ? "" : ra[0]).value_or(static_cast<double>(r));
      d.diverge_signals.push_back(signals[k]);
      d.diverge_values.emplace_back(xa.value_or(NAN), xb.value_or(NAN));
    }
  }
  if (!d.diverge_t && ta.rows.size() != tb.rows.size())
    d.trajectory_note = fmt::format("the trajectories agree on their first {} rows; A has {}, B has {}", n,
                                    ta.rows.size(), tb.rows.size());

  // Agents (and the other per-record logs' callers): first differing record.
  std::error_code ec;
  if (fs::is_directory(req.a / "agents", ec))
    for (const auto& e : fs::directory_iterator(req.a / "agents")) {
      // Either run's logs may be plain or compressed.
      const std::string name = output_name(e.path().filename().string());
      const std::string agent = fs::path(name).stem().string();
      const auto ra = read_records(e.path()), rb = read_records(find_output(req.b / "agents", name));
      const std::size_t m = std::min(ra.size(), rb.size());
      for (std::size_t i = 0; i < m; ++i) {
        AgentDivergence ad;
        for (const char* f : {"mode", "proposal", "rationale"})
          if (field(ra[i], f) != field(rb[i], f)) ad.fields.push_back(f);
        if (ad.fields.empty()) continue;
        ad.agent = agent;
        ad.t = ra[i].value("t", 0.0);
        ad.a = field(ra[i], ad.fields.front());
        ad.b = field(rb[i], ad.fields.front());
        if (!d.diverge_t || ad.t <= *d.diverge_t) d.agents.push_back(std::move(ad));
        break;
      }
    }
  std::sort(d.agents.begin(), d.agents.end(), [](const auto& x, const auto& y) {
    return x.t != y.t ? x.t < y.t : x.agent < y.agent;
  });

  const fs::path fa = req.a / "metrics.json", fb = req.b / "metrics.json";
  const nlohmann::json xa = fs::exists(fa) ? read_json(fa) : nlohmann::json::object();
  const nlohmann::json xb = fs::exists(fb) ? read_json(fb) : nlohmann::json::object();
  std::map<std::string, int> names;
  for (const auto& [k, v] : xa.items()) names[k] |= 1;
  for (const auto& [k, v] : xb.items()) names[k] |= 2;
  for (const auto& [k, which] : names) {
    nlohmann::json row = {{"a", xa.value(k, nlohmann::json())}, {"b", xb.value(k, nlohmann::json())}};
    if (row["a"].is_number() && row["b"].is_number())
      row["diff"] = row["b"].get<double>() - row["a"].get<double>();
    if (row["a"] != row["b"]) d.metrics_differ = true;
    d.metrics[k] = row;
  }
  return d;
}

nlohmann::json RunDiff::to_json() const {
  nlohmann::json j;
  j["identical"] = identical();
  j["inputs_differ"] = !config_patch.empty();
  j["config_patch"] = config_patch;
  if (diverge_t) {
    nlohmann::json sigs = nlohmann::json::array();
    for (std::size_t i = 0; i < diverge_signals.size(); ++i)
      sigs.push_back({{"signal", diverge_signals[i]}, {"a", diverge_values[i].first}, {"b", diverge_values[i].second}});
    j["trajectory"] = {{"t", *diverge_t}, {"signals", sigs}};
  } else {
    j["trajectory"] = nullptr;
  }
  if (!trajectory_note.empty()) j["trajectory_note"] = trajectory_note;
  j["agents"] = nlohmann::json::array();
  for (const auto& a : agents)
    j["agents"].push_back({{"agent", a.agent}, {"t", a.t}, {"fields", a.fields}, {"a", a.a}, {"b", a.b}});
  j["metrics"] = metrics;
  return j;
}

std::string RunDiff::to_text(const std::string& name_a, const std::string& name_b) const {
  std::string out = fmt::format("A: {}\nB: {}\n", name_a, name_b);
  if (identical()) return out + "identical: same inputs, trajectories, agent records and metrics\n";
  if (config_patch.empty()) {
    out += "inputs: the same resolved document\n";
  } else {
    out += fmt::format("inputs: the resolved documents differ in {} place(s)\n", config_patch.size());
    for (const auto& op : config_patch)
      out += fmt::format("  {} {}{}\n", op.value("op", ""), op.value("path", ""),
                         op.contains("value") ? " = " + op["value"].dump() : "");
  }
  if (diverge_t) {
    out += fmt::format("trajectories: first diverge at t = {} s in {}", fmt_t(*diverge_t), diverge_signals.front());
    out += fmt::format(" (A {:.10g}, B {:.10g})", diverge_values.front().first, diverge_values.front().second);
    if (diverge_signals.size() > 1) {
      out += "; also";
      for (std::size_t i = 1; i < diverge_signals.size(); ++i) out += " " + diverge_signals[i];
    }
    out += "\n";
  } else {
    out += "trajectories: no difference beyond the tolerance\n";
  }
  if (!trajectory_note.empty()) out += "  " + trajectory_note + "\n";
  for (const auto& a : agents)
    out += fmt::format("agent {}: first differs at t = {} s in {} (A {}, B {})\n", a.agent, fmt_t(a.t),
                       fmt::join(a.fields, ", "), a.a.dump(), a.b.dump());
  std::size_t width = 6;
  for (const auto& [k, v] : metrics.items()) width = std::max(width, k.size());
  out += fmt::format("{:<{}}  {:>14}  {:>14}  {:>14}\n", "metric", width, "A", "B", "B - A");
  for (const auto& [k, v] : metrics.items()) {
    auto cell = [](const nlohmann::json& x) { return x.is_number() ? fmt::format("{:.6g}", x.get<double>()) : std::string("-"); };
    out += fmt::format("{:<{}}  {:>14}  {:>14}  {:>14}{}\n", k, width, cell(v["a"]), cell(v["b"]),
                       v.contains("diff") ? cell(v["diff"]) : std::string("-"), v["a"] != v["b"] ? "  *" : "");
  }
  return out;
}

}  // namespace arcmas
