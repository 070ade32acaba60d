#include "campaign/campaign.hpp"

#include <algorithm>
#include <cstdint>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "base/errors.hpp"
#include "config/document.hpp"
#include "config/schema_dir.hpp"
#include "base/sha256.hpp"

namespace arcmas {

namespace fs = std::filesystem;

namespace {

[[noreturn]] void fail(const Document& doc, const std::string& pointer, const std::string& message) {
  throw ConfigError(locate(doc.map, pointer, message));
}

// "k=v" -> "v".
std::string value_of(const std::string& assignment) { return assignment.substr(assignment.find('=') + 1); }

// A point's label: the value when it sets one key, or several keys to one
// value (the same rate on every agent); else the assignments joined.
GridPoint grid_point(const nlohmann::json& j) {
  GridPoint p;
  if (j.is_string())
    p.overrides.push_back(j.get<std::string>());
  else
    for (const auto& o : j) p.overrides.push_back(o.get<std::string>());
  const std::string first = value_of(p.overrides.front());
  const bool same = std::all_of(p.overrides.begin(), p.overrides.end(),
                                [&](const std::string& o) { return value_of(o) == first; });
  p.label = same ? first : fmt::format("{}", fmt::join(p.overrides, "; "));
  return p;
}

// The grid's dimensions: an axis alone, or a zip group of axes walked
// together. Each dimension is a list of index tuples into its axes.
struct Dimension {
  std::vector<std::size_t> axes;
  std::size_t length{0};
};

std::vector<Dimension> dimensions(const Document& doc, const Campaign& c) {
  std::map<std::string, std::size_t> axis_index;
  for (std::size_t i = 0; i < c.axes.size(); ++i) axis_index[c.axes[i].name] = i;
  std::vector<int> group_of(c.axes.size(), -1);
  for (std::size_t g = 0; g < c.zip.size(); ++g) {
    for (std::size_t k = 0; k < c.zip[g].size(); ++k) {
      const std::string ptr = fmt::format("/zip/{}/{}", g, k);
      const auto it = axis_index.find(c.zip[g][k]);
      if (it == axis_index.end())
        fail(doc, ptr, fmt::format("'{}' is not a grid axis", c.zip[g][k]));
      if (group_of[it->second] >= 0)
        fail(doc, ptr, fmt::format("axis '{}' is already in a zip group", c.zip[g][k]));
      group_of[it->second] = static_cast<int>(g);
      const std::size_t n0 = c.axes[axis_index.at(c.zip[g][0])].points.size();
      if (c.axes[it->second].points.size() != n0)
        fail(doc, ptr, fmt::format("axis '{}' has {} points and '{}' has {}; zipped axes need as many", c.zip[g][k], c.axes[it->second].points.size(), c.zip[g][0], n0));
    }
  }
  std::vector<Dimension> dims;
  std::set<int> placed;
  for (std::size_t i = 0; i < c.axes.size(); ++i) {
    if (group_of[i] < 0) {
      dims.push_back({{i}, c.axes[i].points.size()});
    } else if (placed.insert(group_of[i]).second) {
      Dimension d;
      for (const auto& name : c.zip[static_cast<std::size_t>(group_of[i])]) d.axes.push_back(axis_index.at(name));
      std::sort(d.axes.begin(), d.axes.end());
      d.length = c.axes[i].points.size();
      dims.push_back(d);
    }
  }
  return dims;
}

// Every grid point as one index per axis, the last dimension fastest.
std::vector<std::vector<std::size_t>> grid_points(const std::vector<Dimension>& dims, std::size_t n_axes) {
  std::vector<std::vector<std::size_t>> out;
  std::vector<std::size_t> at(dims.size(), 0);
  while (true) {
    std::vector<std::size_t> point(n_axes, 0);
    for (std::size_t d = 0; d < dims.size(); ++d)
      for (auto a : dims[d].axes) point[a] = at[d];
    out.push_back(point);
    std::size_t d = dims.size();
    while (d > 0) {
      --d;
      if (++at[d] < dims[d].length) break;
      at[d] = 0;
      if (d == 0) return out;
    }
    if (dims.empty()) return out;
  }
}

// The most runs one campaign plans, exclusions not counted (as many as
// seeds.count allows for one scenario and architecture).
constexpr std::uint64_t kMaxPlannedRuns = 100000;

std::uint64_t saturating_product(std::uint64_t a, std::uint64_t b) {
  if (a != 0 && b > UINT64_MAX / a) return UINT64_MAX;
  return a * b;
}

std::string exclude_text(const nlohmann::json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

std::vector<std::string> strings(const nlohmann::json& j, const char* key) {
  std::vector<std::string> out;
  if (j.contains(key))
    for (const auto& s : j.at(key)) out.push_back(s.get<std::string>());
  return out;
}

}  // namespace

std::uint64_t derived_seed(std::uint64_t campaign_seed, std::uint64_t index) {
  std::uint64_t z = campaign_seed + (index + 1) * 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return z >> 1;
}

Campaign load_campaign(const fs::path& file) {
  Document doc = load_yaml_file(file);
  validate_against(doc, load_schema_file(schema_dir() / "campaign.schema.json"));
  const nlohmann::json& j = doc.json;
  Campaign c;
  c.file = file;
  c.name = j.at("name").get<std::string>();
  c.scenarios = strings(j, "scenarios");
  c.architectures = strings(j, "architectures");
  c.common_overrides = strings(j, "set");
  // outputs: is shorthand for the overrides that set the runs' outputs key.
  if (j.contains("outputs") && j["outputs"].is_object())
    for (const char* key : {"level", "compression", "compression_level", "significant_digits", "cassette"})
      if (j["outputs"].contains(key) && (j["outputs"][key].is_string() || j["outputs"][key].is_number_integer()))
        c.common_overrides.push_back(fmt::format("outputs.{}={}", key,
                                                 j["outputs"][key].is_string() ? j["outputs"][key].get<std::string>()
                                                                               : j["outputs"][key].dump()));
  c.report = strings(j, "report");
  c.figures = strings(j, "figures");
  c.limits = read_limits(doc, "/limits", true);
  const nlohmann::json& seeds = j.at("seeds");
  if (seeds.is_array()) {
    std::set<std::uint64_t> seen;
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      const auto s = seeds[i].get<std::uint64_t>();
      if (!seen.insert(s).second) fail(doc, fmt::format("/seeds/{}", i), fmt::format("seed {} is listed twice", s));
      c.seeds.push_back(s);
    }
    c.seed_rule = {{"rule", "listed"}};
  } else {
    const auto count = seeds.at("count").get<std::uint64_t>();
    const auto base = seeds.at("campaign_seed").get<std::uint64_t>();
    for (std::uint64_t i = 0; i < count; ++i) c.seeds.push_back(derived_seed(base, i));
    c.seed_rule = {{"rule", "derived"},
                   {"count", count},
                   {"campaign_seed", base},
                   {"derivation",
                    "seed i (from 0) = (SplitMix64 output i+1 from state campaign_seed) >> 1, where output k is "
                    "mix(campaign_seed + k * 0x9E3779B97F4A7C15) with mix(z): z ^= z >> 30; z *= "
                    "0xBF58476D1CE4E5B9; z ^= z >> 27; z *= 0x94D049BB133111EB; z ^= z >> 31"}};
  }
  if (j.contains("grid"))
    for (const auto& [name, points] : j.at("grid").items()) {
      GridAxis axis{name, {}};
      for (const auto& p : points) axis.points.push_back(grid_point(p));
      c.axes.push_back(std::move(axis));
    }
  if (j.contains("zip"))
    for (const auto& g : j.at("zip")) c.zip.push_back(g.get<std::vector<std::string>>());

  const fs::path base = file.parent_path();
  auto resolve = [&](const char* key, const std::vector<std::string>& names) {
    std::vector<std::pair<fs::path, std::string>> out;
    for (std::size_t i = 0; i < names.size(); ++i) {
      const fs::path p = base / names[i];
      const std::string ptr = fmt::format("/{}/{}", key, i);
      if (!fs::is_regular_file(p)) fail(doc, ptr, fmt::format("no such file: {}", p.string()));
      out.push_back({p, sha256_file(p)});
    }
    return out;
  };
  const auto scen = resolve("scenarios", c.scenarios);
  const auto arch = resolve("architectures", c.architectures);

  const std::vector<Dimension> dims = dimensions(doc, c);
  // The plan is built in memory before anything runs (about 5 KB a run):
  // its size is checked first, so that a grid of many axes is refused
  // instead of exhausting memory while it is expanded.
  std::uint64_t n_points = 1;
  for (const auto& d : dims) n_points = saturating_product(n_points, d.length);
  const std::uint64_t planned = saturating_product(
      saturating_product(saturating_product(c.scenarios.size(), c.architectures.size()), n_points), c.seeds.size());
  if (planned > kMaxPlannedRuns)
    fail(doc, j.contains("grid") ? "/grid" : "/seeds",
         fmt::format("the plan has {}{} runs ({} scenarios x {} architectures x {}{} grid points x {} seeds); a campaign plans "
                     "at most {}: split it",
                     planned == UINT64_MAX ? "more than " : "", planned, c.scenarios.size(), c.architectures.size(),
                     n_points == UINT64_MAX ? "more than " : "", n_points, c.seeds.size(), kMaxPlannedRuns));
  const auto points = grid_points(dims, c.axes.size());

  // Each exclude entry: key -> value; a run matching all of them is left out.
  std::vector<std::map<std::string, std::string>> excludes;
  std::vector<std::map<std::string, bool>> exclude_used;
  if (j.contains("exclude")) {
    for (std::size_t e = 0; e < j.at("exclude").size(); ++e) {
      std::map<std::string, std::string> entry;
      for (const auto& [k, v] : j.at("exclude")[e].items()) {
        const bool known = k == "scenario" || k == "architecture" || k == "seed" ||
                           std::any_of(c.axes.begin(), c.axes.end(), [&](const GridAxis& a) { return a.name == k; });
        if (!known)
          fail(doc, child_pointer(fmt::format("/exclude/{}", e), k),
               fmt::format("'{}' is neither scenario, architecture, seed nor a grid axis", k));
        entry[k] = exclude_text(v);
      }
      excludes.push_back(entry);
    }
  }
  std::vector<std::set<std::string>> matched(excludes.size());

  std::set<std::string> ids;
  std::size_t combination = 0;
  for (std::size_t s = 0; s < c.scenarios.size(); ++s)
    for (std::size_t a = 0; a < c.architectures.size(); ++a)
      for (const auto& point : points) {
        PlannedRun base_run;
        base_run.scenario = c.scenarios[s];
        base_run.architecture = c.architectures[a];
        base_run.scenario_file = scen[s].first;
        base_run.architecture_file = arch[a].first;
        base_run.scenario_sha256 = scen[s].second;
        base_run.architecture_sha256 = arch[a].second;
        base_run.overrides = c.common_overrides;
        for (std::size_t x = 0; x < c.axes.size(); ++x) {
          const GridPoint& gp = c.axes[x].points[point[x]];
          base_run.grid[c.axes[x].name] = gp.label;
          base_run.overrides.insert(base_run.overrides.end(), gp.overrides.begin(), gp.overrides.end());
        }
        base_run.point = combination;
        bool any = false;
        for (auto seed : c.seeds) {
          PlannedRun r = base_run;
          r.seed = seed;
          std::map<std::string, std::string> keys = r.grid;
          keys["scenario"] = fs::path(r.scenario).stem().string();
          keys["architecture"] = fs::path(r.architecture).stem().string();
          keys["seed"] = std::to_string(seed);
          bool excluded = false;
          for (std::size_t e = 0; e < excludes.size(); ++e) {
            bool all = true;
            for (const auto& [k, v] : excludes[e]) {
              const bool hit = keys.at(k) == v || (k == "scenario" && r.scenario == v) ||
                               (k == "architecture" && r.architecture == v);
              if (hit) matched[e].insert(k);
              all = all && hit;
            }
            excluded = excluded || all;
          }
          if (excluded) continue;
          const nlohmann::json inputs = {{"scenario", r.scenario},
                                         {"scenario_sha256", r.scenario_sha256},
                                         {"architecture", r.architecture},
                                         {"architecture_sha256", r.architecture_sha256},
                                         {"overrides", r.overrides},
                                         {"seed", r.seed}};
          r.id = sha256_hex(inputs.dump()).substr(0, 12);
          if (!ids.insert(r.id).second)
            fail(doc, fmt::format("/scenarios/{}", s),
                 fmt::format("two runs have the same inputs ({} with {}, seed {}); list each file and point once",
                             r.scenario, r.architecture, r.seed));
          r.index = c.runs.size();
          c.runs.push_back(std::move(r));
          any = true;
        }
        if (any) ++combination;
      }
  for (std::size_t e = 0; e < excludes.size(); ++e)
    for (const auto& [k, v] : excludes[e])
      if (!matched[e].count(k))
        fail(doc, child_pointer(fmt::format("/exclude/{}", e), k), fmt::format("no run has {} '{}'", k, v));
  if (c.runs.empty()) fail(doc, "/exclude", "every run is excluded; the plan is empty");
  return c;
}

nlohmann::json plan_json(const Campaign& c) {
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& r : c.runs)
    runs.push_back({{"id", r.id},
                    {"index", r.index},
                    {"scenario", r.scenario},
                    {"scenario_sha256", r.scenario_sha256},
                    {"architecture", r.architecture},
                    {"architecture_sha256", r.architecture_sha256},
                    {"grid", r.grid},
                    {"overrides", r.overrides},
                    {"seed", r.seed},
                    {"point", r.point},
                    {"dir", "runs/" + r.id}});
  nlohmann::json axes = nlohmann::json::array();
  for (const auto& a : c.axes) {
    nlohmann::json pts = nlohmann::json::array();
    for (const auto& p : a.points) pts.push_back({{"label", p.label}, {"overrides", p.overrides}});
    axes.push_back({{"name", a.name}, {"points", pts}});
  }
  nlohmann::json seeds = c.seed_rule;
  seeds["values"] = c.seeds;
  return {{"campaign", c.name},
          {"file", utf8_or_replaced(c.file.filename().string())},
          {"scenarios", c.scenarios},
          {"architectures", c.architectures},
          {"seeds", seeds},
          {"set", c.common_overrides},
          {"grid", axes},
          {"zip", c.zip},
          {"report", c.report},
          {"figures", c.figures},
          {"runs", runs}};
}

std::vector<PlannedRun> shard(const std::vector<PlannedRun>& runs, std::size_t k, std::size_t n) {
  std::vector<PlannedRun> out;
  for (const auto& r : runs)
    if (r.index % n == k - 1) out.push_back(r);
  return out;
}

std::pair<std::size_t, std::size_t> parse_shard(const std::string& text) {
  const auto bad = [&](const std::string& why) {
    return ConfigError(fmt::format("--shard '{}': {}; expected K/N with 1 <= K <= N", text, why));
  };
  const auto slash = text.find('/');
  if (slash == std::string::npos) throw bad("no '/'");
  auto number = [&](const std::string& s) {
    if (s.empty() || s.size() > 9 || s.find_first_not_of("0123456789") != std::string::npos)
      throw bad(fmt::format("'{}' is not a whole number", s));
    return static_cast<std::size_t>(std::stoul(s));
  };
  const std::size_t k = number(text.substr(0, slash));
  const std::size_t n = number(text.substr(slash + 1));
  if (n == 0 || k == 0 || k > n) throw bad("K is out of range");
  return {k, n};
}

}  // namespace arcmas
