// arcmas serve end to end: the real server on a free port over a folder, a
// run started after it, the list and the trajectory it serves against the
// files, paths outside the folder refused, stopped by SIGINT.
#include <catch2/catch.hpp>

#include <chrono>
#include <csignal>
#include <fstream>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;
namespace fs = std::filesystem;
using Catch::Matchers::Contains;

namespace {

// `arcmas ARGS...` started in the background, its output into @p log.
pid_t start(const std::vector<std::string>& args, const fs::path& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    std::vector<char*> argv;
    std::string exe = cli_path().string();
    argv.push_back(exe.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

// The exit status of @p pid, waiting at most @p seconds (-1: still running, then killed).
int finish(pid_t pid, double seconds) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int status = 0;
  while (std::chrono::steady_clock::now() < until) {
    if (waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return -1;
}

nlohmann::json run_entry(const nlohmann::json& index, const std::string& path) {
  for (const auto& r : index.at("runs"))
    if (r.at("path") == path) return r;
  return nullptr;
}

}  // namespace

TEST_CASE("serve: a run started after the server shows up, grows, and its data equals trajectory.csv", "[slow]") {
  TempDir tmp("e2e-serve");
  const fs::path root = tmp.path() / "runs";
  fs::create_directories(root);
  const fs::path log = tmp.path() / "serve.log";
  const pid_t server = start({"serve", root.string(), "--port", "0"}, log);
  int port = 0;
  for (int i = 0; i < 100 && port == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::smatch m;
    const std::string text = read_file(log);
    if (std::regex_search(text, m, std::regex(R"(http://127\.0\.0\.1:([0-9]+)/)"))) port = std::stoi(m[1]);
  }
  INFO(read_file(log));
  REQUIRE(port > 0);
  httplib::Client client("127.0.0.1", port);
  client.set_read_timeout(20, 0);
  auto index = [&] {
    auto res = client.Get("/api/runs");
    REQUIRE(res);
    REQUIRE(res->status == 200);
    return nlohmann::json::parse(res->body);
  };
  CHECK(index().at("runs").empty());

  // The pages: no request may leave the server.
  for (const char* page : {"/", "/run?run=x"}) {
    auto res = client.Get(page);
    REQUIRE(res);
    CHECK(res->status == 200);
    CHECK_THAT(res->get_header_value("Content-Security-Policy"), Contains("default-src 'none'"));
    CHECK_THAT(res->get_header_value("Content-Security-Policy"), Contains("connect-src 'self'"));
    CHECK(res->body.find("http://") == std::string::npos);
    CHECK(res->body.find("https://") == std::string::npos);
    CHECK(res->body.find("innerHTML") == std::string::npos);
  }

  // A run of several seconds (C on the 4-day scenario, the emulated stand-in).
  const fs::path run_dir = root / "c4day";
  const pid_t run = start({"-q", "run", scenario("mixed_4day").string(), scenario("llm_mas_c").string(), "--out",
                           run_dir.string()},
                          tmp.path() / "run.log");
  double first = -1.0, later = -1.0;
  for (int i = 0; i < 600; ++i) {
    const auto r = run_entry(index(), "c4day");
    if (!r.is_null() && r.at("status") == "running" && r.at("progress").get<double>() > 0) {
      if (first < 0) first = r.at("progress").get<double>();
      else if (r.at("progress").get<double>() > first) {
        later = r.at("progress").get<double>();
        CHECK(r.at("eta_s").is_number());
        CHECK(r.at("stand_in") == true);
        break;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  INFO("progress seen " << first << " then " << later);
  CHECK(first > 0.0);
  CHECK(later > first);

  // While it runs: what is served is a prefix of the file, in whole lines.
  {
    auto res = client.Get("/api/trajectory?run=c4day&offset=0");
    REQUIRE(res);
    REQUIRE(res->status == 200);
    const auto chunk = nlohmann::json::parse(res->body);
    const std::string text = chunk.at("text");
    CHECK((text.empty() || text.back() == '\n'));
    CHECK(read_file(run_dir / "trajectory.csv").compare(0, text.size(), text) == 0);
  }
  REQUIRE(finish(run, 300) == 0);
  const auto done = run_entry(index(), "c4day");
  CHECK(done.at("status") == "complete");
  CHECK(done.at("progress") == 1.0);
  CHECK(done.at("metrics").contains("heater_kWh"));

  // Complete: the chunks, read as the page reads them, are the file.
  std::string served;
  std::uint64_t offset = 0;
  for (int i = 0; i < 1000; ++i) {
    auto res = client.Get(fmt::format("/api/trajectory?run=c4day&offset={}", offset));
    REQUIRE(res);
    const auto chunk = nlohmann::json::parse(res->body);
    served += chunk.at("text").get<std::string>();
    offset = chunk.at("next");
    if (chunk.at("at_end")) break;
  }
  CHECK(served == read_file(run_dir / "trajectory.csv"));

  // Outside the folder: refused, whatever the spelling.
  fs::create_directories(tmp.path() / "outside");
  std::ofstream(tmp.path() / "outside" / "manifest.json") << "{}";
  fs::create_symlink(tmp.path() / "outside", root / "link");
  for (const std::string bad : {"../outside", "%2E%2E/outside", "/etc", "c4day/../../outside", "link"}) {
    INFO(bad);
    auto res = client.Get("/api/trajectory?run=" + bad);
    REQUIRE(res);
    CHECK(res->status == 403);
  }
  // Read-only: nothing but GET.
  auto post = client.Post("/api/runs", "x", "text/plain");
  REQUIRE(post);
  CHECK(post->status != 200);

  // The server wrote nothing into the folder.
  std::size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(root)) files += e.is_regular_file() ? 1 : 0;
  std::size_t run_files = 0;
  for (const auto& e : fs::recursive_directory_iterator(run_dir)) run_files += e.is_regular_file() ? 1 : 0;
  CHECK(files == run_files);

  kill(server, SIGINT);
  CHECK(finish(server, 10) == 0);
  CHECK_THAT(read_file(log), Contains("stopped"));
}

TEST_CASE("serve: a folder that is not one, a remote address without --allow-remote, a bad port: exit 2") {
  TempDir tmp("e2e-serve-bad");
  auto r = run_cli("serve " + (tmp.path() / "nope").string());
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Contains("not a directory"));
  r = run_cli("serve " + tmp.path().string() + " --host 0.0.0.0");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Contains("--host 0.0.0.0: not a loopback address"));
  r = run_cli("serve " + tmp.path().string() + " --port 70000");
  CHECK(r.exit_code == 2);
}
