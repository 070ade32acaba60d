#include "output/run_directory.hpp"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include <fmt/format.h>

#include "arcmas/toolkit/bounded_json.hpp"
#include "base/errors.hpp"
#include "config/document.hpp"

namespace arcmas {

namespace {

namespace fs = std::filesystem;

constexpr std::size_t kManifestReserve = 16384;

/** The hidden siblings a run builds in: ".<name>.arcmas-<pid>.<what>". */
std::string sibling_prefix(const fs::path& dir) { return "." + dir.filename().string() + ".arcmas-"; }

fs::path sibling(const fs::path& dir, const char* what) {
  return dir.parent_path() / fmt::format("{}{}.{}", sibling_prefix(dir), getpid(), what);
}

/** Siblings left by a run that was killed before it could tidy up. */
void remove_stale_siblings(const fs::path& dir) {
  std::error_code ec;
  const fs::path parent = dir.parent_path().empty() ? fs::path(".") : dir.parent_path();
  const std::string prefix = sibling_prefix(dir);
  for (const auto& e : fs::directory_iterator(parent, ec)) {
    const std::string n = e.path().filename().string();
    if (n.rfind(prefix, 0) != 0) continue;
    const long pid = std::strtol(n.c_str() + prefix.size(), nullptr, 10);
    if (pid <= 0 || (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH)) fs::remove_all(e.path(), ec);
  }
}

bool is_arcmas_run(const fs::path& dir) {
  nlohmann::json m;
  try {
    m = sdk::parse_bounded_json(read_text_file(dir / "manifest.json"));
  } catch (const std::exception&) {
    return false;  // missing, unreadable, malformed or past a bound
  }
  return m.is_object() && m.contains("engine") && m["engine"].is_object() && m["engine"].value("name", "") == "arcmas";
}

bool inside(const fs::path& file, const fs::path& dir) {
  std::error_code ec;
  const fs::path f = fs::weakly_canonical(fs::absolute(file), ec);
  if (ec) return false;
  const fs::path d = fs::weakly_canonical(fs::absolute(dir), ec);
  if (ec) return false;
  auto fi = f.begin();
  for (auto di = d.begin(); di != d.end(); ++di, ++fi)
    if (di->empty())
      continue;
    else if (fi == f.end() || *fi != *di)
      return false;
  return true;
}

void write_all(int fd, const std::string& text, const fs::path& path) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t w = ::write(fd, text.data() + done, text.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0)
      throw RunError(fmt::format("{}: write failed: {}", path.string(), std::strerror(w < 0 ? errno : ENOSPC)));
    done += static_cast<std::size_t>(w);
  }
}

}  // namespace

RunDirectory::RunDirectory(const fs::path& dir, bool force, const nlohmann::json& manifest,
                           const std::vector<fs::path>& inputs)
    : dir_(dir) {
  std::error_code ec;
  if (!dir_.parent_path().empty()) {
    fs::create_directories(dir_.parent_path(), ec);
    if (ec) throw ConfigError(fmt::format("{}: cannot create: {}", dir_.parent_path().string(), ec.message()));
  }
  // Before anything is looked at: another process writing this directory
  // (a live run, a resume) keeps it, whatever --force says.
  lock_.emplace(dir_);
  remove_stale_siblings(dir_);
  bool replace = false;
  if (fs::exists(fs::symlink_status(dir_, ec))) {
    const bool empty_dir = fs::is_directory(dir_, ec) && fs::is_empty(dir_, ec) && !ec;
    if (!empty_dir) {
      if (!force)
        throw ConfigError(fmt::format(
            "{}: run directory exists; use --force to replace it or --out to choose another", dir_.string()));
      if (fs::is_symlink(fs::symlink_status(dir_, ec)) || !fs::is_directory(dir_, ec) || !is_arcmas_run(dir_))
        throw ConfigError(fmt::format(
            "{}: not an arcmas run directory (no manifest.json written by arcmas); --force replaces only those",
            dir_.string()));
      for (const auto& in : inputs)
        if (inside(in, dir_))
          throw ConfigError(fmt::format("{}: holds {}, an input of this run; --force will not replace it",
                                        dir_.string(), in.string()));
    }
    replace = true;
  }

  // Built aside and renamed into place, so the directory never exists
  // without its manifest (a kill at start-up leaves at most a hidden
  // sibling, which the next run in this folder removes).
  const fs::path building = sibling(dir_, "new");
  fs::remove_all(building, ec);
  if (!fs::create_directory(building, ec) || ec)
    throw ConfigError(fmt::format("{}: cannot create: {}", dir_.string(), ec ? ec.message() : "exists"));
  const fs::path final_dir = dir_;
  dir_ = building;
  try {
    write_manifest(manifest);
  } catch (...) {
    fs::remove_all(building, ec);
    throw;
  }
  dir_ = final_dir;
  const fs::path old = sibling(dir_, "old");
  if (replace) {
    fs::remove_all(old, ec);
    fs::rename(dir_, old, ec);
    if (ec) {
      fs::remove_all(building, ec);
      throw RunError(fmt::format("{}: cannot replace: {}", dir_.string(), ec.message()));
    }
  }
  fs::rename(building, dir_, ec);
  if (ec) {
    const std::string why = ec.message();
    if (replace) fs::rename(old, dir_, ec);
    fs::remove_all(building, ec);
    throw RunError(fmt::format("{}: cannot create: {}", dir_.string(), why));
  }
  if (replace) fs::remove_all(old, ec);
}

RunDirectory::RunDirectory(const fs::path& dir, ResumeGate* resume) : dir_(dir), resume_(resume) {}

void RunDirectory::write_atomically(const std::string& name, const std::string& text, bool reserve) const {
  const auto final_path = dir_ / name;
  const auto tmp = dir_ / (name + ".tmp");
  try {
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (fd < 0) throw RunError(fmt::format("{}: cannot open for writing: {}", tmp.string(), std::strerror(errno)));
    try {
      write_all(fd, text, tmp);
    } catch (...) {
      ::close(fd);
      throw;
    }
    // Best effort: a disk too small for the reserve still gets the manifest.
    if (reserve) (void)::fallocate(fd, FALLOC_FL_KEEP_SIZE, 0, static_cast<off_t>(text.size() + kManifestReserve));
    if (::close(fd) != 0) throw RunError(fmt::format("{}: write failed: {}", tmp.string(), std::strerror(errno)));
    std::error_code ec;
    fs::rename(tmp, final_path, ec);
    if (ec) throw RunError(fmt::format("{}: cannot rename: {}", tmp.string(), ec.message()));
  } catch (const RunError&) {
    std::error_code ec;
    fs::remove(tmp, ec);
    if (!reserve) throw;
    // The disk is full: overwrite the manifest in place, into the room
    // reserved behind it when it was first written.
    const int fd = ::open(final_path.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd < 0) throw;
    try {
      if (::pwrite(fd, text.data(), text.size(), 0) != static_cast<ssize_t>(text.size()) ||
          ::ftruncate(fd, static_cast<off_t>(text.size())) != 0)
        throw RunError(fmt::format("{}: write failed: {}", final_path.string(), std::strerror(errno)));
    } catch (...) {
      ::close(fd);
      throw;
    }
    ::close(fd);
  }
}

void RunDirectory::write_manifest(const nlohmann::json& manifest) const {
  write_atomically("manifest.json", manifest.dump(2) + "\n", true);
}

void RunDirectory::write_metrics(const nlohmann::json& metrics) const {
  write_atomically("metrics.json", metrics.dump(2) + "\n", false);
}
std::unique_ptr<LineWriter> RunDirectory::log_writer(const std::string& name) const {
  return std::make_unique<LineWriter>(dir_ / output_file_name(outputs_, name), resume_, outputs_.compression_level);
}

void RunDirectory::begin_trajectory(const std::vector<std::string>& columns, std::size_t n_winners,
                                    const std::vector<std::string>& elements) {
  if (!records()) return;
  trajectory_ = std::make_unique<TrajectoryWriter>(dir_ / output_file_name(outputs_, "trajectory.csv"), columns,
                                                   n_winners, elements, resume_, outputs_.compression_level,
                                                   outputs_.significant_digits);
}

void RunDirectory::trajectory_row(const double* values, const int32_t* winners) {
  if (trajectory_) trajectory_->row(values, winners);
}

void RunDirectory::begin_agents(const std::vector<std::string>& names) {
  if (!records()) return;
  for (const auto& n : names) agents_.push_back(log_writer("agents/" + n + ".jsonl"));
  orchestrator_ = log_writer("orchestrator.jsonl");
}

void RunDirectory::agent_record(std::size_t index, std::string_view json_line) {
  if (records()) agents_.at(index)->line(json_line);
}

void RunDirectory::orchestrator_record(std::string_view json_line) {
  if (orchestrator_) orchestrator_->line(json_line);
}

void RunDirectory::begin_supervisor() {
  if (records()) supervisor_ = log_writer("supervisor.jsonl");
}

void RunDirectory::supervisor_record(std::string_view json_line) {
  if (supervisor_) supervisor_->line(json_line);
}

void RunDirectory::begin_controller() {
  if (records()) controller_ = log_writer("controller.jsonl");
}

void RunDirectory::controller_record(std::string_view json_line) {
  if (controller_) controller_->line(json_line);
}

void RunDirectory::tick() {
  if (trajectory_) {
    trajectory_->tick();
    trajectory_->check();
  }
  if (orchestrator_) orchestrator_->flush_if_due();
  if (supervisor_) supervisor_->flush_if_due();
  if (controller_) controller_->flush_if_due();
  for (auto& a : agents_) a->flush_if_due();
}

void RunDirectory::close() {
  flush();
  if (trajectory_) trajectory_->close();
  if (orchestrator_) orchestrator_->close();
  if (supervisor_) supervisor_->close();
  if (controller_) controller_->close();
  for (auto& a : agents_) a->close();
}

void RunDirectory::flush() {
  if (trajectory_) trajectory_->flush();
  if (orchestrator_) orchestrator_->flush();
  if (supervisor_) supervisor_->flush();
  if (controller_) controller_->flush();
  for (auto& a : agents_) a->flush();
}

}  // namespace arcmas
