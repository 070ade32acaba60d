#include "output/run_directory.hpp"

#include <cstdio>
#include <fstream>

#include <fmt/format.h>

#include "config/config_error.hpp"

namespace arcmas {

RunDirectory::RunDirectory(const std::filesystem::path& dir, bool force) : dir_(dir) {
  std::error_code ec;
  if (std::filesystem::exists(dir_, ec)) {
    if (!force)
      throw ConfigError(fmt::format("{}: run directory exists; use --force to replace it or --out to choose another",
                                    dir_.string()));
    std::filesystem::remove_all(dir_, ec);
    if (ec) throw ConfigError(fmt::format("{}: cannot remove: {}", dir_.string(), ec.message()));
  }
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw ConfigError(fmt::format("{}: cannot create: {}", dir_.string(), ec.message()));
}

void RunDirectory::write_atomically(const std::string& name, const std::string& text) const {
  const auto final_path = dir_ / name;
  const auto tmp = dir_ / (name + ".tmp");
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    out.flush();
    if (!out) throw RunError(fmt::format("{}: write failed", tmp.string()));
  }
  std::filesystem::rename(tmp, final_path);
}

void RunDirectory::write_manifest(const nlohmann::json& manifest) const {
  write_atomically("manifest.json", manifest.dump(2) + "\n");
}

void RunDirectory::write_metrics(const nlohmann::json& metrics) const {
  write_atomically("metrics.json", metrics.dump(2) + "\n");
}

void RunDirectory::begin_trajectory(const std::vector<std::string>& columns, std::size_t n_winners,
                                    const std::vector<std::string>& elements) {
  trajectory_ = std::make_unique<TrajectoryWriter>(dir_ / "trajectory.csv", columns, n_winners, elements);
}

void RunDirectory::trajectory_row(const double* values, const int32_t* winners) {
  trajectory_->row(values, winners);
}

void RunDirectory::begin_agents(const std::vector<std::string>& names) {
  for (const auto& n : names) agents_.push_back(std::make_unique<LineWriter>(dir_ / "agents" / (n + ".jsonl")));
  orchestrator_ = std::make_unique<LineWriter>(dir_ / "orchestrator.jsonl");
}

void RunDirectory::agent_record(std::size_t index, std::string_view json_line) {
  agents_.at(index)->line(json_line);
}

void RunDirectory::orchestrator_record(std::string_view json_line) { orchestrator_->line(json_line); }

void RunDirectory::tick() {
  if (trajectory_) {
    trajectory_->tick();
    trajectory_->check();
  }
  if (orchestrator_) orchestrator_->flush_if_due();
  for (auto& a : agents_) a->flush_if_due();
}

void RunDirectory::flush() {
  if (trajectory_) trajectory_->flush();
  if (orchestrator_) orchestrator_->flush();
  for (auto& a : agents_) a->flush();
}

}  // namespace arcmas
