// arcmas serve end to end: the real server on a free port over a folder, a
// run started after it, the list and the trajectory it serves against the
// files, paths outside the folder refused, stopped by SIGINT; and its run
// page in headless Chromium (tests/support/cdp_serve_check.py), drawing
// the growing run with the report's charts.
#include <catch2/catch.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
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

#include "report/figure_data.hpp"
#include "report/interactive_figures.hpp"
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

// The port `arcmas serve` printed into @p log, or 0 after 10 s.
int served_port(const fs::path& log) {
  for (int i = 0; i < 100; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::smatch m;
    const std::string text = read_file(log);
    if (std::regex_search(text, m, std::regex(R"(http://127\.0\.0\.1:([0-9]+)/)"))) return std::stoi(m[1]);
  }
  return 0;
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
  const int port = served_port(log);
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

  // The pages: no request may leave the server. The run page inlines the
  // charting library when it is installed (its licence comment names its
  // home page) and the chart script (the SVG namespace of its export); the
  // rest of the page names no address.
  std::string why;
  const auto lib = arcmas::find_chart_library(why);
  for (const char* page : {"/", "/run?run=x"}) {
    auto res = client.Get(page);
    REQUIRE(res);
    CHECK(res->status == 200);
    CHECK_THAT(res->get_header_value("Content-Security-Policy"), Contains("default-src 'none'"));
    CHECK_THAT(res->get_header_value("Content-Security-Policy"), Contains("connect-src 'self'"));
    std::string body = res->body;
    if (std::string(page) != "/") {
      if (lib) {
        const auto at = body.find(lib->js);
        REQUIRE(at != std::string::npos);
        body.erase(at, lib->js.size());
        const auto charts = body.find(arcmas::report_charts_js());
        REQUIRE(charts != std::string::npos);
        body.erase(charts, std::string(arcmas::report_charts_js()).size());
      } else {
        CHECK_THAT(body, Contains("Simple drawing: the charting library uPlot is not installed"));
      }
    }
    CHECK(body.find("http://") == std::string::npos);
    CHECK(body.find("https://") == std::string::npos);
    CHECK(body.find("innerHTML") == std::string::npos);
  }
  // Any other file of a run, or a name that climbs out of it: refused.
  for (const std::string bad : {"manifest.json", "agents/../manifest.json", "llm/calls.jsonl", "agents/a/b.jsonl"}) {
    INFO(bad);
    auto res = client.Get("/api/file?run=x&file=" + httplib::detail::encode_query_param(bad));
    REQUIRE(res);
    CHECK(res->status == 403);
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
  // An agent's log, the same way; an absent one says so.
  {
    auto res = client.Get("/api/file?run=c4day&file=agents/tc_5.jsonl&offset=0");
    REQUIRE(res);
    REQUIRE(res->status == 200);
    const auto chunk = nlohmann::json::parse(res->body);
    CHECK(chunk.at("exists") == true);
    CHECK(chunk.at("at_end") == true);
    CHECK(chunk.at("text") == read_file(run_dir / "agents" / "tc_5.jsonl"));
    res = client.Get("/api/file?run=c4day&file=agents/nobody.jsonl&offset=0");
    REQUIRE(res);
    CHECK(nlohmann::json::parse(res->body).at("exists") == false);
  }
  // The figures the page draws: the scenario's overlay and the run's agents and MVs.
  {
    auto res = client.Get("/api/figure_layout?run=c4day");
    REQUIRE(res);
    REQUIRE(res->status == 200);
    const auto layout = nlohmann::json::parse(res->body);
    CHECK(layout.at("t_to_h") == 96);
    CHECK(layout.at("group") == "llm_mas_c");
    CHECK(layout.at("agents").size() == 6);
    CHECK(layout.at("winners") == nlohmann::json::array({"u1", "u2"}));
    CHECK(layout.at("overlay").at("panels").at(0).at("limits").size() == 2);
  }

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

namespace {

// The interpreter that can import websocket, or "".
std::string python_with_websocket() {
  for (const char* python : {"python3", "/usr/bin/python3"})
    if (run_command(fmt::format("{} -c 'import websocket' 2>/dev/null", python)).exit_code == 0) return python;
  return "";
}

// @p a and @p b, figure data of one run, agree: the same figures, panels,
// series, raster rows and states, and every number within the 7
// significant digits figure_data.json keeps. The first difference, or "".
std::string figure_data_difference(const nlohmann::json& a, const nlohmann::json& b, const std::string& at = "") {
  if (a.is_number() && b.is_number()) {
    const double x = a.get<double>(), y = b.get<double>();
    return std::abs(x - y) <= 1e-6 * std::max(std::abs(x), std::abs(y)) + 1e-12
               ? ""
               : fmt::format("{}: {} against {}", at, a.dump(), b.dump());
  }
  if (a.type() != b.type()) return fmt::format("{}: {} against {}", at, a.dump().substr(0, 80), b.dump().substr(0, 80));
  if (a.is_array()) {
    if (a.size() != b.size()) return fmt::format("{}: {} items against {}", at, a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i)
      if (auto d = figure_data_difference(a[i], b[i], fmt::format("{}[{}]", at, i)); !d.empty()) return d;
    return "";
  }
  if (a.is_object()) {
    for (const auto& [k, v] : a.items()) {
      if (!b.contains(k)) return fmt::format("{}.{}: only in the first", at, k);
      if (auto d = figure_data_difference(v, b.at(k), at + "." + k); !d.empty()) return d;
    }
    for (const auto& [k, v] : b.items())
      if (!a.contains(k)) return fmt::format("{}.{}: only in the second", at, k);
    return "";
  }
  return a == b ? "" : fmt::format("{}: {} against {}", at, a.dump(), b.dump());
}

}  // namespace

TEST_CASE("serve: the run page draws a growing run with the report's charts, zooms together and toggles", "[slow]") {
  if (run_command("command -v chromium").exit_code != 0) {
    skip_test("chromium is not installed (Debian package 'chromium'); the page is not loaded");
    return;
  }
  const std::string python = python_with_websocket();
  if (python.empty()) {
    skip_test("no python3 with the websocket module (Debian package 'python3-websocket')");
    return;
  }
  std::string why;
  if (!arcmas::find_chart_library(why)) {
    skip_test("uPlot is not installed (bash tools/install-deps.sh, then configure again): " + why);
    return;
  }
  TempDir tmp("e2e-serve-page");
  const fs::path root = tmp.path() / "runs";
  fs::create_directories(root);
  const fs::path log = tmp.path() / "serve.log";
  const pid_t server = start({"serve", root.string(), "--port", "0"}, log);
  const int port = served_port(log);
  INFO(read_file(log));
  REQUIRE(port > 0);

  // C on the 4-day scenario, started after the server and paced (0.2 s of
  // every second) like a run that waits on a model, so that the page sees
  // it grow; its outputs do not depend on the pace.
  const fs::path run_dir = root / "live";
  const pid_t run = start({"-q", "run", scenario("mixed_4day").string(), scenario("llm_mas_c").string(), "--out",
                           run_dir.string()},
                          tmp.path() / "run.log");
  std::atomic<bool> pacing{true};
  std::thread pacer([&] {
    while (pacing) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      kill(run, SIGSTOP);
      std::this_thread::sleep_for(std::chrono::milliseconds(800));
      kill(run, SIGCONT);
    }
  });
  const auto r = run_command(fmt::format("timeout 400 {} {} chromium 'http://127.0.0.1:{}/run?run=live' {} {}", python,
                                         (source_dir() / "tests" / "support" / "cdp_serve_check.py").string(), port,
                                         tmp.path().string(), run_dir.string()));
  pacing = false;
  pacer.join();
  kill(run, SIGCONT);
  const int run_exit = finish(run, 300);
  kill(server, SIGINT);
  CHECK(finish(server, 10) == 0);
  INFO(r.output.substr(0, 6000));
  REQUIRE(r.exit_code == 0);
  REQUIRE(run_exit == 0);
  const auto nl = r.output.find_last_of('\n', r.output.size() >= 2 ? r.output.size() - 2 : 0);
  const nlohmann::json b = nlohmann::json::parse(nl == std::string::npos ? r.output : r.output.substr(nl + 1));

  CHECK(b["console_errors"] == nlohmann::json::array());
  CHECK(b["external_requests"] == nlohmann::json::array());
  REQUIRE(b["charts"] == true);
  CHECK(b["figures"] ==
        nlohmann::json::array({"overlay", "modes", "winners", "supervisor_regime", "supervisor_parameters"}));

  // Two reads while the run writes: the figures grew, and each time their
  // buckets are those of the file's first bytes, up to the last row read.
  const auto& reads = b["reads"];
  REQUIRE(reads.size() == 2);
  for (const auto& rd : reads) {
    CHECK(rd["rows"].get<int>() > 0);
    CHECK(rd["rows"] == rd["text_rows"]);
    CHECK(rd["compared"].get<int>() > 1000);
    CHECK(rd["prefix_mismatches"] == 0);
  }
  CHECK(reads[1]["rows"].get<int>() > reads[0]["rows"].get<int>());
  CHECK(reads[1]["filled"].get<int>() > reads[0]["filled"].get<int>());
  // The 1000 ppm comfort line's label (3000 ppm is off the scale) inside the plot area.
  CHECK(b["limit_labels"]["drawn"].get<int>() >= 1);
  CHECK(b["limit_labels"]["outside_plot_area"] == 0);
  CHECK(b["plot_area"]["colours"].get<int>() > 20);
  CHECK(b["plot_area"]["variance"].get<double>() > 100.0);

  // Hovering reads out the time and the value there.
  CHECK_THAT(b["hover"].get<std::string>(), Catch::Matches("t = [0-9.]+ h · llm_mas_c C: [0-9.]+"));

  // A drag on the first panel zoomed every plot (panels, rasters, the
  // supervisor's parameters) to one range, and rows read later kept it.
  const auto& zoom = b["zoom"];
  for (const auto& x : zoom["before"]) CHECK(x == nlohmann::json::array({0, 96}));
  const double lo = zoom["after"][0][0], hi = zoom["after"][0][1];
  CHECK(lo > 0.0);
  CHECK(hi < 96.0);
  CHECK(hi > lo);
  REQUIRE(zoom["after"].size() == zoom["before"].size());
  for (const auto& x : zoom["after"]) {
    CHECK(x[0].get<double>() == Approx(lo));
    CHECK(x[1].get<double>() == Approx(hi));
  }
  CHECK(zoom["kept"] == zoom["after"]);

  // The first legend entry (C: its line and band) went off, nothing else.
  const auto& shown0 = b["toggle"]["before"];
  const auto& shown1 = b["toggle"]["after"];
  REQUIRE(shown0.size() == shown1.size());
  REQUIRE(shown0.size() >= 2);
  CHECK(shown0[0] == nlohmann::json::array({nlohmann::json::array({true, true, true})}));
  CHECK(shown1[0] == nlohmann::json::array({nlohmann::json::array({false, false, false})}));
  for (std::size_t i = 1; i < shown1.size(); ++i) CHECK(shown1[i] == shown0[i]);
  CHECK(b["toggle"]["pressed"] == "false");

  CHECK(b["export"]["svg_head"] == "<svg ");
  CHECK(b["export"]["svg_parses"] == true);
  CHECK(b["export"]["png_head"] == "data:image/png;base64,");

  // Complete and read again: the page's figure data is what figure_data()
  // (arcmas plot, arcmas compare) makes of the same run.
  const std::string trajectory = read_file(run_dir / "trajectory.csv");
  CHECK(b["final"]["offset"] == trajectory.size());
  CHECK(b["final"]["rows"] == std::count(trajectory.begin(), trajectory.end(), '\n') - 1);
  const nlohmann::json page = nlohmann::json::parse(read_file(b["final"]["file"].get<std::string>()));
  arcmas::FigureDataRequest request;
  request.runs = {run_dir};
  nlohmann::json data = arcmas::figure_data(request);
  for (auto& f : data["figures"])
    for (auto& row : f.value("rows", nlohmann::json::array())) REQUIRE(row["decimated"] == false);
  const std::string diff = figure_data_difference(page["figures"], data["figures"], "figures");
  INFO(diff);
  CHECK(diff.empty());
  CHECK(page["t_to_h"] == data["t_to_h"]);
  CHECK(page["columns"] == data["columns"]);
}

TEST_CASE("serve: the figure layout of a scenario without figures: is figure_data()'s default set") {
  TempDir tmp("e2e-serve-layout");
  const fs::path run_dir = tmp.path() / "qt";
  const auto r = run_cli(fmt::format("-q run {} {} --out {}", scenario("overflow", "quadtank").string(),
                                     scenario("minphase_pi", "quadtank").string(), run_dir.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const nlohmann::json layout = arcmas::figure_layout(run_dir);
  arcmas::FigureDataRequest request;
  request.runs = {run_dir};
  const nlohmann::json data = arcmas::figure_data(request);
  CHECK(layout.at("overlay").at("title") == data.at("figures").at(0).at("title"));
  CHECK_THAT(layout.at("overlay").at("title").get<std::string>(), Contains("declares no figures"));
  // Panel by panel the same signals, except the disturbances, which the
  // figures show only once they move (here they never do).
  std::vector<std::string> shown, laid_out;
  for (const auto& p : data.at("figures").at(0).at("panels")) shown.push_back(p.at("title"));
  for (const auto& p : layout.at("overlay").at("panels")) {
    if (p.at("moving_only") == p.at("signals")) continue;
    laid_out.push_back(p.at("title"));
  }
  CHECK(laid_out == shown);
  CHECK(layout.at("overlay").at("panels").at(0).at("signals") == nlohmann::json::array({"h1", "sp_h1"}));
  CHECK(layout.at("agents") == nlohmann::json::array({"level_1", "level_2"}));
  CHECK(layout.at("winners") == nlohmann::json::array({"v1", "v2"}));
  CHECK(layout.at("t_to_s").get<double>() == Approx(3000));
}
