#include "report/run_index.hpp"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <fstream>
#include <limits>
#include <map>
#include <system_error>

#include <fmt/format.h>

#include "arcmas/duration.hpp"
#include "codec/compression.hpp"
#include "codec/output_file.hpp"
#include "run/json_files.hpp"

namespace arcmas {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// How deep below the root runs and campaigns are looked for: a campaign's
// runs sit at CAMPAIGN/runs/RUN, a compare's at COMPARE/runs/RUN.
constexpr int kMaxDepth = 5;

std::string read_bytes(const fs::path& p, std::uint64_t from = 0,
                       std::size_t at_most = std::numeric_limits<std::size_t>::max()) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return {};
  in.seekg(static_cast<std::streamoff>(from));
  if (at_most == std::numeric_limits<std::size_t>::max()) return std::string(std::istreambuf_iterator<char>(in), {});
  std::string out(at_most, '\0');
  in.read(out.data(), static_cast<std::streamsize>(at_most));
  out.resize(static_cast<std::size_t>(in.gcount()));
  return out;
}

// A run output file as text: a plain file from byte @p from_plain (a live
// run's may end in a torn line, which the callers cut), a compressed one
// decoded whole by the output reader; "" where it cannot be read (yet).
std::string trajectory_text(const fs::path& file, std::uint64_t from_plain) {
  if (compression_of(file) == Compression::none) return read_bytes(file, from_plain);
  try {
    return read_output(file).text;
  } catch (const std::exception&) {
    return {};
  }
}

// The text up to and with its last newline.
std::string whole_lines(std::string text) {
  const auto end = text.rfind('\n');
  text.resize(end == std::string::npos ? 0 : end + 1);
  return text;
}

// The first field of the last whole line after the header, as a number.
std::optional<double> last_time(const fs::path& file) {
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  if (ec) return std::nullopt;
  const bool plain = compression_of(file) == Compression::none;
  // A plain file's tail is enough; a compressed one is decoded whole.
  const std::uint64_t tail = 1 << 16;
  std::string text = whole_lines(trajectory_text(file, plain && size > tail ? size - tail : 0));
  if (text.empty()) return std::nullopt;
  text.pop_back();
  const auto start = text.rfind('\n');
  if (start == std::string::npos && (!plain || size <= tail)) return std::nullopt;  // the header alone
  const std::string line = start == std::string::npos ? text : text.substr(start + 1);
  try {
    std::size_t used = 0;
    const double t = std::stod(line.substr(0, line.find(',')), &used);
    return used > 0 ? std::optional<double>(t) : std::nullopt;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

std::optional<double> seconds_of(const json& v) {
  if (const auto us = sdk::duration_value(v)) return static_cast<double>(*us) * 1e-6;
  return std::nullopt;
}

// "2026-12-24T07:33:34Z" as seconds since the epoch.
std::optional<double> utc_seconds(const std::string& text) {
  std::tm tm{};
  if (!strptime(text.c_str(), "%Y-%m-%dT%H:%M:%SZ", &tm)) return std::nullopt;
  return static_cast<double>(timegm(&tm));
}

bool uses_stand_in(const json& manifest) {
  const json& backends = manifest.contains("config") ? manifest["config"].value("llm_backends", json::object())
                                                     : json::object();
  for (const auto& [role, b] : backends.items())
    if (b.is_object() && b.value("plugin", "") == "emulated") return true;
  return false;
}

json run_entry(const fs::path& root, const fs::path& dir) {
  json r;
  r["path"] = fs::relative(dir, root).generic_string();
  json manifest;
  try {
    manifest = read_manifest(dir / "manifest.json");
  } catch (const std::exception& e) {
    r["status"] = "unreadable";
    r["problem"] = e.what();
    return r;
  }
  const json config = manifest.value("config", json::object());
  r["scenario"] = manifest.value("scenario", "");
  r["architecture"] = manifest.value("architecture", "");
  r["seed"] = manifest.value("seed", json());
  const std::string status = manifest.value("status", "");
  r["status"] = status;
  r["stand_in"] = uses_stand_in(manifest);
  const auto duration = config.contains("duration") ? seconds_of(config["duration"]) : std::nullopt;
  r["duration_s"] = duration ? json(*duration) : json();
  const fs::path trajectory = find_output(dir, "trajectory.csv");
  const auto t = trajectory.empty() ? std::nullopt : last_time(trajectory);
  r["t_s"] = t ? json(*t) : json();
  double progress = status == "complete" ? 1.0 : 0.0;
  if (status != "complete" && t && duration && *duration > 0) progress = std::clamp(*t / *duration, 0.0, 1.0);
  r["progress"] = progress;
  const json wall = manifest.value("wall", json::object());
  std::optional<double> elapsed;
  if (wall.contains("elapsed_s") && wall["elapsed_s"].is_number()) {
    elapsed = wall["elapsed_s"].get<double>();
  } else if (wall.contains("started_utc") && wall["started_utc"].is_string()) {
    if (const auto started = utc_seconds(wall["started_utc"].get<std::string>())) {
      const double now = static_cast<double>(std::chrono::duration_cast<std::chrono::seconds>(
                                                  std::chrono::system_clock::now().time_since_epoch())
                                                  .count());
      elapsed = std::max(0.0, now - *started);
    }
  }
  r["elapsed_s"] = elapsed ? json(*elapsed) : json();
  r["eta_s"] = status == "running" && elapsed && progress > 0 ? json(*elapsed * (1.0 - progress) / progress) : json();
  const json metrics = read_json_or_null(dir / "metrics.json");
  r["metrics"] = metrics.is_object() ? metrics : json();
  return r;
}

}  // namespace

json index_runs(const fs::path& root) {
  json runs = json::array(), campaigns = json::array();
  std::error_code ec;
  std::vector<fs::path> run_dirs, campaign_dirs;
  if (fs::is_regular_file(root / "manifest.json", ec)) run_dirs.push_back(root);
  if (fs::is_regular_file(root / "campaign.json", ec)) campaign_dirs.push_back(root);
  for (auto it = fs::recursive_directory_iterator(root, fs::directory_options::skip_permission_denied, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (it.depth() >= kMaxDepth) it.disable_recursion_pending();
    if (!it->is_directory(ec) || it->is_symlink(ec)) {
      if (it->is_symlink(ec)) it.disable_recursion_pending();
      continue;
    }
    if (fs::is_regular_file(it->path() / "manifest.json", ec)) {
      run_dirs.push_back(it->path());
      it.disable_recursion_pending();  // a run directory holds no runs
    } else if (fs::is_regular_file(it->path() / "campaign.json", ec)) {
      campaign_dirs.push_back(it->path());
    }
  }
  std::sort(run_dirs.begin(), run_dirs.end());
  std::sort(campaign_dirs.begin(), campaign_dirs.end());
  for (const auto& d : run_dirs) runs.push_back(run_entry(root, d));
  for (const auto& c : campaign_dirs) {
    const std::string rel = fs::relative(c, root).generic_string();
    std::map<std::string, int> by_status;
    int n = 0;
    for (const auto& r : runs) {
      const std::string p = r["path"].get<std::string>();
      if (rel == "." || p.rfind(rel + "/", 0) == 0) {
        ++by_status[r.value("status", "")];
        ++n;
      }
    }
    const json plan = read_json_or_null(c / "campaign.json");
    json entry = {{"path", rel}, {"runs", n}, {"by_status", by_status}};
    if (plan.is_object() && plan.contains("runs") && plan["runs"].is_array()) entry["planned"] = plan["runs"].size();
    campaigns.push_back(entry);
  }
  return {{"runs", runs}, {"campaigns", campaigns}};
}

std::optional<fs::path> path_under(const fs::path& root, const std::string& relative) {
  const fs::path rel(relative);
  if (relative.empty() || rel.is_absolute() || rel.has_root_name() || rel.has_root_directory()) return std::nullopt;
  for (const auto& part : rel)
    if (part == "..") return std::nullopt;
  std::error_code ec;
  const fs::path base = fs::weakly_canonical(root, ec);
  if (ec) return std::nullopt;
  const fs::path full = fs::weakly_canonical(base / rel, ec);
  if (ec) return std::nullopt;
  // Inside the root, symbolic links resolved: its parts begin with the root's.
  auto b = base.begin(), f = full.begin();
  for (; b != base.end(); ++b, ++f)
    if (f == full.end() || *b != *f) return std::nullopt;
  return full;
}

TrajectoryChunk read_trajectory_chunk(const fs::path& run_dir, std::uint64_t offset, std::size_t max_bytes) {
  return read_output_chunk(run_dir, "trajectory.csv", offset, max_bytes);
}

TrajectoryChunk read_output_chunk(const fs::path& run_dir, const std::string& name, std::uint64_t offset,
                                  std::size_t max_bytes) {
  TrajectoryChunk out;
  out.next = offset;
  const fs::path file = find_output(run_dir, name);
  if (file.empty()) {
    out.at_end = true;
    return out;
  }
  std::string raw;
  bool to_end = true;  // raw holds everything from the offset that was there
  if (compression_of(file) == Compression::none) {
    // Read from the offset only as far as the chunk needs (one byte past
    // the bound: a line ending right at it is whole); all the rest when
    // one line is longer than the bound.
    raw = read_bytes(file, offset, max_bytes + 1);
    if (raw.size() > max_bytes && raw.rfind('\n', max_bytes) == std::string::npos) raw = read_bytes(file, offset);
    else if (raw.size() > max_bytes) {
      std::error_code ec;
      const auto size = fs::file_size(file, ec);
      to_end = !ec && size <= offset + raw.size();
    }
  } else {
    raw = trajectory_text(file, 0);
    raw = offset < raw.size() ? raw.substr(offset) : std::string();
  }
  std::string text = whole_lines(raw);
  if (text.size() > max_bytes) {
    auto cut = text.rfind('\n', max_bytes);
    if (cut == std::string::npos) cut = text.find('\n');  // one line longer than the bound: sent whole
    text.resize(cut + 1);
  }
  // At the end when no whole line is left beyond what is sent.
  out.at_end = to_end && raw.find('\n', text.size()) == std::string::npos;
  out.next = offset + text.size();
  out.text = std::move(text);
  return out;
}

}  // namespace arcmas
