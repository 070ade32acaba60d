// arcmas plot on real runs: short Case IIB runs of A (arc, no agents) and C
// (llm_mas_c: six agents and a supervisor, the emulated stand-in), drawn
// together; the figures are read back from the PNGs and figures.json.
#include <catch2/catch.hpp>

#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace arcmas::test;
namespace fs = std::filesystem;

namespace {

// 20 000 s of Case IIB reach T_out = -20 degC: every panel moves, C's
// selectors change winners and C's supervisor changes regime.
void run_short(const std::string& arch, const fs::path& out) {
  auto r = run_cli(fmt::format("-q run {} {} --out {} --set duration=20000", scenario("case_iib").string(),
                               scenario(arch).string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
}

std::size_t trajectory_rows(const fs::path& run) { return read_csv(run / "trajectory.csv").size() - 1; }

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) out.push_back(line);
  return out;
}

// `arcmas <args>` with @p env (VAR=value words) in its environment.
CommandResult run_cli_with(const std::string& env, const std::string& args) {
  return run_command(env + " " + cli_path().string() + " " + args);
}

const nlohmann::json* figure(const nlohmann::json& index, const std::string& file) {
  for (const auto& f : index.at("figures"))
    if (f.at("file") == file) return &f;
  return nullptr;
}

}  // namespace

TEST_CASE("plot draws the scenario's overlay, the mode, winner and supervisor figures of A and C", "[slow]") {
  const std::string python = python_with_matplotlib();
  if (python.empty()) {
    skip_test("python3-matplotlib is not installed (tools/install-deps.sh --tests installs it); the figures are not checked");
    return;
  }
  TempDir tmp("e2e-plot");
  const auto a = tmp.path() / "arc", c = tmp.path() / "llm_mas_c", figs = tmp.path() / "figs";
  run_short("arc", a);
  run_short("llm_mas_c", c);
  auto r = run_cli(fmt::format("plot {} {} -o {}", a.string(), c.string(), figs.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  const auto index = nlohmann::json::parse(read_file(figs / "figures.json"));
  INFO(index.dump(1));

  // The overlay: the four panels case_iib.yaml declares, one series per run
  // in each, every trajectory row drawn; C's label says it used the stand-in.
  const auto* overlay = figure(index, "overlay.png");
  REQUIRE(overlay != nullptr);
  CHECK(overlay->at("kind") == "overlay");
  CHECK(overlay->at("runs") == nlohmann::json({"arc", "llm_mas_c"}));
  const auto& panels = overlay->at("panels");
  REQUIRE(panels.size() == 4);
  const std::vector<std::string> titles = {"CO2", "barn temperature", "fan", "outdoor temperature"};
  for (std::size_t p = 0; p < panels.size(); ++p) {
    CHECK(panels[p].at("title") == titles[p]);
    const auto& series = panels[p].at("series");
    REQUIRE(series.size() == 2);
    CHECK(series[0].at("label") == "arc");
    CHECK(series[1].at("label") == "llm_mas_c [emulated]");
    CHECK(series[0].at("points") == trajectory_rows(a));
    CHECK(series[1].at("points") == trajectory_rows(c));
  }
  CHECK(index.at("note").get<std::string>().find("emulated") != std::string::npos);

  // A mode raster for the multi-agent run only: one row per agent, each
  // with every record its agent wrote.
  CHECK(figure(index, "modes_arc.png") == nullptr);
  const auto* modes = figure(index, "modes_llm_mas_c.png");
  REQUIRE(modes != nullptr);
  const auto& rows = modes->at("panels").at(0).at("series");
  REQUIRE(rows.size() == 6);
  for (const auto& row : rows) {
    const auto log = c / "agents" / (row.at("label").get<std::string>() + ".jsonl");
    REQUIRE(fs::exists(log));
    CHECK(row.at("points") == lines_of(read_file(log)).size());
  }

  // The winner raster: a panel per MV, a row per run.
  const auto* winners = figure(index, "winners.png");
  REQUIRE(winners != nullptr);
  REQUIRE(winners->at("panels").size() == 2);
  for (const auto& panel : winners->at("panels")) CHECK(panel.at("series").size() == 2);

  // The supervisor only for C: its regime, then each parameter it sets.
  CHECK(figure(index, "supervisor_arc.png") == nullptr);
  const auto* supervisor = figure(index, "supervisor_llm_mas_c.png");
  REQUIRE(supervisor != nullptr);
  CHECK(supervisor->at("panels").at(0).at("title") == "regime");
  CHECK(supervisor->at("panels").at(0).at("series").at(0).at("points") ==
        lines_of(read_file(c / "supervisor.jsonl")).size());
  CHECK(supervisor->at("panels").size() > 1);
  CHECK(index.at("figures").size() == 4);

  // Every PNG is a real picture: tens of kilobytes, and inside each panel's
  // box more than one colour (background and what is drawn), read back with
  // matplotlib's image reader.
  for (const auto& f : index.at("figures")) CHECK(fs::file_size(figs / f.at("file").get<std::string>()) > 10000);
  auto colours = run_command(fmt::format("{} {} {}", python,
                                         (source_dir() / "tests/support/png_colours.py").string(), figs.string()));
  INFO(colours.output);
  REQUIRE(colours.exit_code == 0);
  std::size_t panels_read = 0;
  for (const auto& line : lines_of(colours.output)) {
    INFO(line);
    CHECK(std::stoi(line.substr(line.rfind('\t') + 1)) >= 2);
    ++panels_read;
  }
  std::size_t panels_listed = 0;
  for (const auto& f : index.at("figures")) panels_listed += f.at("panels").size();
  CHECK(panels_read == panels_listed);

  // The same runs give the same bytes.
  const auto again = tmp.path() / "again";
  REQUIRE(run_cli(fmt::format("plot {} {} -o {}", a.string(), c.string(), again.string())).exit_code == 0);
  CHECK(read_tree(again) == read_tree(figs));
}

TEST_CASE("plot refuses what is not a run directory with one line and exit 2") {
  TempDir tmp("e2e-plot-bad");
  auto r = run_cli(fmt::format("plot {} -o {}", tmp.path().string(), (tmp.path() / "figs").string()));
  CHECK(r.exit_code == 2);
  CHECK(lines_of(r.output) ==
        std::vector<std::string>{fmt::format("error: {}: not a run directory (no manifest.json)", tmp.path().string())});
  // A run directory whose trajectory is gone.
  const auto run = tmp.path() / "run";
  run_short("arc", run);
  fs::remove(run / "trajectory.csv");
  r = run_cli(fmt::format("plot {} -o {}", run.string(), (tmp.path() / "figs").string()));
  CHECK(r.exit_code == 2);
  CHECK(lines_of(r.output) ==
        std::vector<std::string>{fmt::format("error: {}: run directory without trajectory.csv", run.string())});
  CHECK_FALSE(fs::exists(tmp.path() / "figs"));
}

TEST_CASE("plot without matplotlib says what is missing in one line and exits 1") {
  TempDir tmp("e2e-plot-nompl");
  const auto run = tmp.path() / "run";
  run_short("arc", run);
  // An interpreter that runs but cannot import matplotlib: Debian's python3
  // without its site directories where there is one, else a stand-in script.
  std::string python = "/usr/bin/python3 -S";
  if (!fs::exists("/usr/bin/python3")) {
    write_file(tmp.path() / "python", "#!/bin/sh\necho 'No module named matplotlib' >&2\nexit 1\n");
    fs::permissions(tmp.path() / "python", fs::perms::owner_all);
    python = (tmp.path() / "python").string();
  }
  auto r = run_cli_with(fmt::format("ARCMAS_PYTHON='{}'", python),
                        fmt::format("plot {} -o {}", run.string(), (tmp.path() / "figs").string()));
  INFO(r.output);
  CHECK(r.exit_code == 1);
  const auto lines = lines_of(r.output);
  REQUIRE(lines.size() == 1);
  CHECK(lines[0] == fmt::format("error: plot: matplotlib is missing: {} (ARCMAS_PYTHON) cannot import it; "
                                "install it with: apt-get install python3-matplotlib",
                                python));
  CHECK_FALSE(fs::exists(tmp.path() / "figs"));
  // No interpreter at all.
  r = run_cli_with("ARCMAS_PYTHON=/nonexistent/python3",
                   fmt::format("plot {} -o {}", run.string(), (tmp.path() / "figs").string()));
  CHECK(r.exit_code == 1);
  CHECK(lines_of(r.output) ==
        std::vector<std::string>{"error: plot: Python 3 is missing: no /nonexistent/python3 (ARCMAS_PYTHON) could be "
                                 "run; install it with: apt-get install python3 python3-matplotlib"});
}

TEST_CASE("plot with an interpreter that draws nothing fails in one line instead of pointing at no index") {
  TempDir tmp("e2e-plot-true");
  const auto run = tmp.path() / "run", figs = tmp.path() / "figs";
  run_short("arc", run);
  // `true` passes the matplotlib probe (it exits 0) and runs no script.
  auto r = run_cli_with("ARCMAS_PYTHON=true", fmt::format("plot {} -o {}", run.string(), figs.string()));
  CHECK(r.exit_code == 1);
  CHECK(lines_of(r.output) == std::vector<std::string>{fmt::format(
                                  "error: plot: true exited 0 but wrote no {}/figures.json (ARCMAS_PYTHON)",
                                  figs.string())});
  // An index an earlier plot left there is not taken for this one's.
  fs::create_directories(figs);
  write_file(figs / "figures.json", "{\"figures\": [], \"missing\": []}\n");
  r = run_cli_with("ARCMAS_PYTHON=true", fmt::format("plot {} -o {}", run.string(), figs.string()));
  CHECK(r.exit_code == 1);
  // Blanks name no interpreter.
  r = run_cli_with("ARCMAS_PYTHON='  '", fmt::format("plot {} -o {}", run.string(), figs.string()));
  CHECK(r.exit_code == 1);
  CHECK(lines_of(r.output) ==
        std::vector<std::string>{"error: plot: ARCMAS_PYTHON holds only blanks; set it to a Python 3 interpreter "
                                 "with matplotlib, or unset it"});
}

TEST_CASE("a figures: signal that is no trajectory column is refused before the first sample") {
  TempDir tmp("e2e-plot-spec");
  const auto out = tmp.path() / "run";
  auto r = run_cli(fmt::format("run {} {} --out {} --set 'figures.overlay.panels=[{{title: x, signals: [T, nope]}}]'",
                               scenario("case_iib").string(), scenario("arc").string(), out.string()));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK(r.output.find("figures.overlay.panels[0].signals[1]: unknown signal 'nope'; expected one of C, T,") !=
        std::string::npos);
  CHECK_FALSE(fs::exists(out));
}

TEST_CASE("plot: a scenario without figures gets panels by its signals' roles, and --signals, --format, --from and --to choose",
          "[slow]") {
  const std::string python = python_with_matplotlib();
  if (python.empty()) {
    skip_test("python3-matplotlib is not installed (tools/install-deps.sh --tests installs it); the figures are not checked");
    return;
  }
  TempDir tmp("e2e-plot-roles");
  const auto run = tmp.path() / "run";
  // overflow.yaml declares no figures:; Rule-MAS guards its upper tanks.
  auto r = run_cli(fmt::format("-q run {} {} --out {}", scenario("overflow", "quadtank").string(),
                               scenario("nonminphase_rule", "quadtank").string(), run.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);

  const auto figs = tmp.path() / "roles";
  auto p = run_cli(fmt::format("plot {} -o {}", run.string(), figs.string()));
  INFO(p.output);
  REQUIRE(p.exit_code == 0);
  const auto index = nlohmann::json::parse(read_file(figs / "figures.json"));
  const auto* overlay = figure(index, "overlay.png");
  REQUIRE(overlay != nullptr);
  std::vector<std::string> titles;
  for (const auto& panel : overlay->at("panels")) titles.push_back(panel.at("title"));
  // Each state, then the inputs; no disturbance moves in overflow.yaml.
  CHECK(titles == std::vector<std::string>{"h1 (state)", "h2 (state)", "h3 (state)", "h4 (state)", "inputs (MVs)"});
  // A state with the setpoints its agents hold it to: h1 with sp_h1, h3 with h_guard.
  CHECK(overlay->at("panels").at(0).at("series").size() == 2);
  CHECK(overlay->at("panels").at(2).at("series").at(1).at("label").get<std::string>().find("h_guard") !=
        std::string::npos);
  for (const auto& m : index.at("missing")) CHECK(m.get<std::string>().rfind("overlay", 0) != 0);

  // The modes read as meant: IDLE in neutral grey, ACTIVE in the palette's
  // blue (the guards here never saturate; SATURATED would be vermillion).
  const auto* modes = figure(index, "modes_nonminphase_rule.png");
  REQUIRE(modes != nullptr);
  const auto& box = modes->at("panels").at(0).at("box");
  const std::string count = fmt::format(
      "import matplotlib.image as m\n"
      "im = m.imread('{}')[{}:{}, {}:{}, :3]\n"
      "px = [tuple(int(round(c * 255)) for c in p) for row in im for p in row]\n"
      "print(px.count((0xbb, 0xbb, 0xbb)), px.count((0x00, 0x72, 0xb2)))\n",
      (figs / "modes_nonminphase_rule.png").string(), box[1].get<int>(), box[3].get<int>(), box[0].get<int>(),
      box[2].get<int>());
  write_file(tmp.path() / "count.py", count);
  auto c = run_command(python + " " + (tmp.path() / "count.py").string());
  INFO(c.output);
  REQUIRE(c.exit_code == 0);
  std::istringstream counts(c.output);
  long idle = 0, active = 0;
  counts >> idle >> active;
  CHECK(idle > 1000);
  CHECK(active > 10);

  // Chosen signals, SVG, a window: the files, their panels, the same bytes twice.
  for (const char* name : {"svg1", "svg2"}) {
    auto s = run_cli(fmt::format("plot {} -o {} --signals h3,v2 --format svg --from '10 min' --to 1800", run.string(),
                                 (tmp.path() / name).string()));
    INFO(s.output);
    REQUIRE(s.exit_code == 0);
  }
  const auto svg_index = nlohmann::json::parse(read_file(tmp.path() / "svg1" / "figures.json"));
  const auto* svg = figure(svg_index, "overlay.svg");
  REQUIRE(svg != nullptr);
  REQUIRE(svg->at("panels").size() == 2);
  CHECK(svg->at("panels").at(0).at("title") == "h3");
  CHECK(svg->at("panels").at(1).at("title") == "v2");
  const std::string text = read_file(tmp.path() / "svg1" / "overlay.svg");
  CHECK(text.find("<svg") != std::string::npos);
  CHECK(text.find("<dc:date>") == std::string::npos);
  CHECK(read_tree(tmp.path() / "svg1") == read_tree(tmp.path() / "svg2"));
  auto pdf = run_cli(fmt::format("plot {} -o {} --format pdf", run.string(), (tmp.path() / "pdf").string()));
  REQUIRE(pdf.exit_code == 0);
  CHECK(read_file(tmp.path() / "pdf" / "winners.pdf").rfind("%PDF", 0) == 0);

  // Bad choices: one line, exit 2, nothing drawn.
  for (const auto& [args, message] : std::vector<std::pair<std::string, std::string>>{
           {"--signals h3,nope", "error: --signals: 'nope' is no column of run nonminphase_rule's trajectory"},
           {"--from 2x", "error: --from: '2x' is not a time from the run's start"},
           {"--from 100 --to 50", "error: --from 100 s is not before --to 50 s"}}) {
    INFO(args);
    const auto out = tmp.path() / "bad";
    auto b = run_cli(fmt::format("plot {} -o {} {}", run.string(), out.string(), args));
    CHECK(b.exit_code == 2);
    CHECK_THAT(b.output, Catch::Matchers::Contains(message));
    CHECK(lines_of(b.output).size() == 1);
    CHECK_FALSE(fs::exists(out / "figures.json"));
  }
}
