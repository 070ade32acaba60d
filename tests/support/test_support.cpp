#include "test_support.hpp"

#include "codec/output_file.hpp"

#include <catch2/catch.hpp>
#include <fmt/format.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <unistd.h>

#include <nlohmann/json.hpp>

namespace arcmas::test {

std::filesystem::path source_dir() { return ARCMAS_SOURCE_DIR; }
std::filesystem::path binary_dir() { return ARCMAS_BINARY_DIR; }
std::filesystem::path cli_path() { return ARCMAS_CLI; }
std::filesystem::path test_plugin_dir() { return ARCMAS_TEST_PLUGIN_DIR; }
std::filesystem::path enospc_shim() { return ARCMAS_ENOSPC_SHIM; }

CommandResult run_command(const std::string& command_line) {
  CommandResult r;
  std::string cmd = command_line + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) throw std::runtime_error("cannot run: " + command_line);
  std::array<char, 4096> buf{};
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

TempDir::TempDir(const std::string& tag) {
  static std::atomic<int> counter{0};
  path_ = binary_dir() / "test-tmp" /
          (tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

CommandResult run_cli(const std::string& args) { return run_command(cli_path().string() + " " + args); }

std::string python_with_matplotlib() {
  for (const char* python : {"python3", "/usr/bin/python3"})
    if (run_command(fmt::format("{} -c 'import matplotlib' 2>/dev/null", python)).exit_code == 0) return python;
  return "";
}

std::filesystem::path scenario(const std::string& name, const std::string& plant) {
  return source_dir() / "scenarios" / plant / (name + ".yaml");
}

std::map<std::string, double> read_metrics(const std::filesystem::path& run_dir) {
  std::map<std::string, double> out;
  auto j = nlohmann::json::parse(read_file(run_dir / "metrics.json"));
  for (const auto& [k, v] : j.items()) out[k] = v.get<double>();
  return out;
}

std::vector<std::vector<std::string>> read_csv(const std::filesystem::path& p) { return parse_csv(read_file(p)); }

std::vector<Metrics> run_seeds(const std::filesystem::path& dir, const std::string& scenario_name,
                               const std::string& arch, int n) {
  std::vector<Metrics> runs;
  for (int seed = 1; seed <= n; ++seed) {
    const auto out = dir / fmt::format("s{}", seed);
    auto r = run_cli(fmt::format("run {} {} --out {} -q --seed {}", scenario(scenario_name).string(),
                                 scenario(arch).string(), out.string(), seed));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    runs.push_back(read_metrics(out));
  }
  return runs;
}

double median(const std::vector<Metrics>& runs, const std::string& key) {
  std::vector<double> v;
  for (const auto& m : runs) v.push_back(m.at(key));
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  if (n == 0) throw std::runtime_error("median of no runs");
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string case_iib_table(const std::vector<Metrics>& runs) {
  const auto row = [](const std::string& label, auto value) {
    return fmt::format("{:>4} {:>8.2f} {:>8.2f} {:>8.2f} {:>8.3f} {:>8.1f} {:>8.2f}\n", label, value("T_min"),
                       value("hours_T_below_0"), value("hours_C_above_1000"), value("hours_C_above_3000"),
                       value("heater_kWh"), value("fan_hours"));
  };
  std::string table = fmt::format("{:>4} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8}\n", "seed", "T_min", "T<0 h",
                                  "C>1000 h", "C>3000 h", "heat kWh", "fan h");
  for (std::size_t i = 0; i < runs.size(); ++i)
    table += row(std::to_string(i + 1), [&](const char* k) { return runs[i].at(k); });
  table += row("med", [&](const char* k) { return median(runs, k); });
  return table;
}

std::string drop_torn_tail(const std::string& text) {
  const std::size_t end = text.rfind('\n');
  return end == std::string::npos ? std::string() : text.substr(0, end + 1);
}

std::vector<std::vector<std::string>> parse_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    // RFC 4180 quoting within a line: "a, b" is one cell, "" a quote in it.
    std::vector<std::string> cells;
    std::string cell;
    bool quoted = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
      const char c = line[i];
      if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cell += '"';
        ++i;
      } else if (c == '"') {
        quoted = !quoted;
      } else if (c == ',' && !quoted) {
        cells.push_back(std::move(cell));
        cell.clear();
      } else {
        cell += c;
      }
    }
    if (!line.empty()) cells.push_back(std::move(cell));
    rows.push_back(std::move(cells));
  }
  return rows;
}

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> plan_run_ids(const std::filesystem::path& out) {
  std::vector<std::string> ids;
  const nlohmann::json plan = nlohmann::json::parse(read_file(out / "campaign.json"));
  for (const auto& r : plan.at("runs")) ids.push_back(r.at("id").get<std::string>());
  return ids;
}

int spawn_process(const std::string& program, const std::vector<std::string>& args,
                  const std::filesystem::path& output) {
  const pid_t pid = fork();
  if (pid != 0) return pid;
  const int out = ::open(output.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (out >= 0) {
    dup2(out, 1);
    dup2(out, 2);
  }
  std::vector<char*> argv{const_cast<char*>(program.c_str())};
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  execv(program.c_str(), argv.data());
  _exit(127);
}

int spawn_cli(const std::vector<std::string>& args) { return spawn_process(cli_path().string(), args, "/dev/null"); }

bool kill_after(int pid, std::chrono::microseconds after) {
  std::this_thread::sleep_for(after);
  int status = 0;
  if (waitpid(pid, &status, WNOHANG) == pid) return false;
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return WIFSIGNALED(status);
}

std::map<std::string, std::string> run_outputs(const std::filesystem::path& run_dir, bool replayed) {
  std::map<std::string, std::string> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(run_dir))
    if (e.is_regular_file())
      files[arcmas::output_name(std::filesystem::relative(e.path(), run_dir).string())] =
          arcmas::compression_of(e.path()) == arcmas::Compression::none ? read_file(e.path())
                                                                        : arcmas::read_output_text(e.path());
  files.erase("manifest.json");
  const auto calls = files.find("llm/calls.jsonl");
  if (calls != files.end()) {
    std::string out;
    std::istringstream in(calls->second);
    std::string line;
    while (std::getline(in, line)) {
      auto j = nlohmann::json::parse(line);
      j.erase("latency_s");
      j.erase("endpoint");  // which server of a pool answered, and the wait for its slot: wall-clock facts
      j.erase("queue_wait_s");
      if (replayed) j.erase("plugin");
      out += j.dump() + "\n";
    }
    calls->second = out;
  }
  return files;
}

std::map<std::string, std::string> run_outputs_without_latencies(const std::filesystem::path& run_dir) {
  auto files = run_outputs(run_dir);
  for (auto& [name, text] : files) {
    if (name.rfind("agents/", 0) != 0 && name != "llm/calls.jsonl") continue;
    std::string out;
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
      auto j = nlohmann::json::parse(line, nullptr, false);
      if (!j.is_object()) {
        out += line + "\n";
        continue;
      }
      if (j.contains("detail") && j["detail"].is_object()) j["detail"].erase("latency_s");
      j.erase("model_latency_s");
      j.erase("prompt_tokens");  // a server's prompt cache at the time
      j.erase("cached_tokens");
      out += j.dump() + "\n";
    }
    text = out;
  }
  return files;
}

std::map<std::string, std::string> read_tree(const std::filesystem::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root))
    if (e.is_regular_file()) files[std::filesystem::relative(e.path(), root).string()] = read_file(e.path());
  return files;
}

void write_file(const std::filesystem::path& p, const std::string& text) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary);
  out << text;
}

RecordingHost::RecordingHost() {
  host.struct_size = sizeof(arcmas_host);
  host.ctx = this;
  host.log = [](void* ctx, int32_t, const char* m) { static_cast<RecordingHost*>(ctx)->logs.emplace_back(m ? m : ""); };
  host.param_error = [](void* ctx, const char* key, const char* m) {
    static_cast<RecordingHost*>(ctx)->param_errors.emplace_back(key ? key : "", m ? m : "");
  };
  host.call_llm = nullptr;
}

ScopedPluginPath::ScopedPluginPath(const std::string& value) {
  if (const char* old = std::getenv("ARCMAS_PLUGIN_PATH")) old_ = old;
  ::setenv("ARCMAS_PLUGIN_PATH", value.c_str(), 1);
}

ScopedPluginPath::~ScopedPluginPath() {
  if (old_)
    ::setenv("ARCMAS_PLUGIN_PATH", old_->c_str(), 1);
  else
    ::unsetenv("ARCMAS_PLUGIN_PATH");
}

}  // namespace arcmas::test
