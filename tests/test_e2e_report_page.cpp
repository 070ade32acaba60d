// The interactive report page in headless Chromium, driven through the
// DevTools protocol (tests/support/cdp_report_check.py): it loads with no
// console error and no request leaving the page; a drag across one plot
// zooms every linked time axis; a legend click hides its series; every
// figure's screenshot is not blank; a 20-series legend stays off the plot
// area; SVG and PNG exports are made. Without Chromium or python3-websocket
// the tests are skipped (and fail under CI).
#include <catch2/catch.hpp>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "figure_data_fixture.hpp"
#include "report/report_html.hpp"
#include "test_support.hpp"

using namespace arcmas;
using namespace arcmas::test;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

// The interpreter that can import websocket, or "" (skipped).
std::string python_with_websocket() {
  for (const char* python : {"python3", "/usr/bin/python3"})
    if (run_command(fmt::format("{} -c 'import websocket' 2>/dev/null", python)).exit_code == 0) return python;
  return "";
}

// What the browser saw of @p html, or null when a tool is missing (skipped).
json browse(const TempDir& tmp, const std::string& html) {
  if (run_command("command -v chromium").exit_code != 0) {
    skip_test("chromium is not installed (Debian package 'chromium'); the page is not loaded");
    return nullptr;
  }
  const std::string python = python_with_websocket();
  if (python.empty()) {
    skip_test("no python3 with the websocket module (Debian package 'python3-websocket')");
    return nullptr;
  }
  const fs::path page = tmp.path() / "report.html";
  write_file(page, html);
  const auto r = run_command(fmt::format("timeout 240 {} {} chromium {} {}", python,
                                         (source_dir() / "tests" / "support" / "cdp_report_check.py").string(),
                                         page.string(), tmp.path().string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  // The JSON is the last line; chromium may print before it.
  const auto nl = r.output.find_last_of('\n', r.output.size() >= 2 ? r.output.size() - 2 : 0);
  return json::parse(nl == std::string::npos ? r.output : r.output.substr(nl + 1));
}

// The page compare writes, with @p data and the installed uPlot, or "" when
// uPlot is not installed (skipped).
std::string interactive_page(const json& data) {
  std::string why;
  auto lib = find_chart_library(why);
  if (!lib) {
    skip_test("uPlot is not installed (bash tools/install-deps.sh, then configure again): " + why);
    return "";
  }
  ReportPage page;
  page.table.scenario = "case_iib";
  page.command_line = "arcmas compare case_iib.yaml arc.yaml rule_mas.yaml llm_mas_c.yaml";
  page.engine_version = "test";
  page.figure_data = data;
  page.chart_library = std::move(lib);
  return report_html(page);
}

}  // namespace

TEST_CASE("report page: figures load, zoom together, toggle, export, and keep the legend off the data", "[slow]") {
  TempDir tmp("e2e-report-page");
  const std::string html = interactive_page(figure_data_fixture());
  if (html.empty()) return;
  const json b = browse(tmp, html);
  if (b.is_null()) return;
  INFO(b.dump(1).substr(0, 4000));
  CHECK(b["console_errors"] == json::array());
  CHECK(b["external_requests"] == json::array());
  REQUIRE(b["charts"] == true);

  // levels (2 panels), overlay (20 series), modes (raster).
  REQUIRE(b["figures"].size() == 3);
  CHECK(b["figures"][0]["plots"] == 2);
  CHECK(b["figures"][1]["legend_entries"] == 20);
  for (const auto& f : b["figures"]) {
    INFO(f["name"]);
    CHECK(f["legend_overlap_px2"].get<double>() == 0.0);
    CHECK(f["legend_width"].get<double>() > 100);
    // A blank or one-colour figure has no variance; curves, bands and text do.
    CHECK(f["screenshot"]["colours"].get<int>() > 50);
    CHECK(f["screenshot"]["variance"].get<double>() > 100.0);
    // The plot areas themselves are drawn (curves, bands, raster spans).
    REQUIRE(f["plot_areas"].size() == f["plots"].get<std::size_t>());
    for (const auto& a : f["plot_areas"]) {
      CHECK(a["colours"].get<int>() > 20);
      CHECK(a["variance"].get<double>() > 100.0);
    }
  }

  // The limit lines' labels sit inside their plot areas, clear of the axes.
  CHECK(b["limit_labels"]["drawn"].get<int>() >= 1);
  CHECK(b["limit_labels"]["outside_plot_area"] == 0);

  // The drag went across a quarter of the first plot: every plot (the
  // other panels, other figures and the raster) shows that same range.
  const json& before = b["zoom"]["before"];
  const json& after = b["zoom"]["after"];
  REQUIRE(after.size() == 4);
  for (const auto& r : before) CHECK(r == json::array({0, 96}));
  const double lo = after[0][0], hi = after[0][1];
  CHECK(lo == Approx(24).margin(1.0));
  CHECK(hi == Approx(48).margin(1.0));
  for (const auto& r : after) {
    CHECK(r[0].get<double>() == Approx(lo));
    CHECK(r[1].get<double>() == Approx(hi));
  }
  // A double-click on the raster zoomed every plot back out.
  for (const auto& r : b["zoom"]["reset"]) CHECK(r == json::array({0, 96}));

  // The first legend entry (A's C, first seed: its line and band) went off;
  // nothing else did.
  const json& shown0 = b["toggle"]["before"];
  const json& shown1 = b["toggle"]["after"];
  REQUIRE(shown0.size() == shown1.size());
  REQUIRE(shown0.size() == 12);
  CHECK(shown1[0] == json::array({json::array({false, false, false})}));
  for (std::size_t i = 1; i < shown1.size(); ++i) CHECK(shown1[i] == shown0[i]);
  CHECK(shown0[0] == json::array({json::array({true, true, true})}));
  CHECK(b["toggle"]["pressed"] == "false");

  for (const auto& e : b["export"]) {
    INFO(e["name"]);
    CHECK(e["svg_head"] == "<svg ");
    CHECK(e["svg_parses"] == true);
    CHECK(e["svg_length"].get<int>() > 2000);
    CHECK(e["png_head"] == "data:image/png;base64,");
    CHECK(e["png_length"].get<int>() > 5000);
  }
}

TEST_CASE("report page: names that try to close the script element are shown as text and run nothing", "[slow]") {
  TempDir tmp("e2e-report-page-hostile");
  const std::string hostile = "</script><script>window.__pwned=1</script><!--\" onmouseover=\"window.__pwned=2";
  FigureDataShape shape;
  shape.title_suffix = hostile;
  shape.reference = true;
  const std::string html = interactive_page(figure_data_fixture(shape));
  if (html.empty()) return;
  const json b = browse(tmp, html);
  if (b.is_null()) return;
  INFO(b.dump(1).substr(0, 3000));
  CHECK(b["pwned"].is_null());
  CHECK(b["console_errors"] == json::array());
  REQUIRE(b["charts"] == true);
  CHECK(b["legend_heads"][0] == "A" + hostile);
  // The overlay's reference line is drawn and has its legend entry: 20 + 1.
  REQUIRE(b["figures"].size() == 3);
  CHECK(b["figures"][1]["legend_entries"] == 21);
}

TEST_CASE("report page: the checker sees a request leaving the page and a console error", "[slow]") {
  // The other tests pass on empty lists: this page shows that they would not.
  TempDir tmp("e2e-report-page-checker");
  const json b = browse(tmp, "<!DOCTYPE html><html><body><img src=\"http://127.0.0.1:9/x.png\">"
                             "<script>console.error('seen')</script></body></html>");
  if (b.is_null()) return;
  INFO(b.dump());
  REQUIRE(b["external_requests"].size() == 1);
  CHECK(b["external_requests"][0] == "http://127.0.0.1:9/x.png");
  CHECK(b["console_errors"].size() >= 1);
  CHECK(b["charts"] == false);
}

TEST_CASE("report page: without the charting library the page is static, says why, and loads cleanly", "[slow]") {
  TempDir tmp("e2e-report-page-static");
  ReportPage page;
  page.table.scenario = "case_iib";
  page.figure_data = figure_data_fixture({.columns = 50});
  page.interactive_note = "the charting library uPlot is not installed";
  const json b = browse(tmp, report_html(page));
  if (b.is_null()) return;
  INFO(b.dump());
  CHECK(b["charts"] == false);
  CHECK(b["static_note"] == "Static figures: the charting library uPlot is not installed.");
  CHECK(b["console_errors"] == json::array());
  CHECK(b["external_requests"] == json::array());
}

TEST_CASE("report page: collect's box plots name the run and seed of the dot under the pointer", "[slow]") {
  TempDir tmp("e2e-report-page-collect");
  std::string why;
  if (!find_chart_library(why)) {
    skip_test("uPlot is not installed (bash tools/install-deps.sh, then configure again): " + why);
    return;
  }
  const fs::path campaign = tmp.path() / "campaign.yaml";
  write_file(campaign, fmt::format("name: boxes\nscenarios: [{}]\narchitectures: [{}, {}]\nseeds: [1, 2]\n"
                                   "set: [duration=3000]\noutputs: {{level: metrics}}\n",
                                   scenario("case_iib").string(), scenario("arc").string(),
                                   scenario("rule_mas").string()));
  const fs::path sweep = tmp.path() / "sweep";
  const auto s = run_cli(fmt::format("sweep {} --out {} -q", campaign.string(), sweep.string()));
  INFO(s.output);
  REQUIRE(s.exit_code == 0);
  const auto c = run_cli(fmt::format("collect {}", sweep.string()));
  INFO(c.output);
  REQUIRE(c.exit_code == 0);
  const json b = browse(tmp, read_file(sweep / "report.html"));
  if (b.is_null()) return;
  INFO(b.dump(1));
  CHECK(b["console_errors"] == json::array());
  CHECK(b["external_requests"] == json::array());
  REQUIRE(b.contains("box_plots"));
  CHECK(b["box_plots"].get<int>() >= 1);
  CHECK(b["box_static_hidden"] == true);
  const std::string name = b["box_hover"]["name"];
  // A run's id and its seed; a run with the same value is named beside it.
  CHECK_THAT(name, Catch::Matches("[0-9a-f]+ \\(seed [12]\\)"));
  CHECK_THAT(b["box_hover"]["readout"].get<std::string>(), Catch::StartsWith(name));
  CHECK_THAT(b["box_hover"]["readout"].get<std::string>(), Catch::Contains(" · case_iib / "));
  CHECK(b["box_away"] == "\u00a0");
}
