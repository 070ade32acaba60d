// arcmas_bench: speed of a whole run against its integrator alone.
//
//   arcmas_bench [SCENARIO ARCHITECTURE] [--repeats N] [--solver NAME]...
//
// For the scenario's own solver, or each --solver given, runs the scenario N times (default 5) with every output
// on (trajectory, agent and orchestrator logs, written to a temporary run
// directory) and N times as an integrator-only loop over the same inputs:
// the same sample grid, disturbance breakpoints and recorded MV commands,
// with no agents, noise, metrics or files. Prints medians, microseconds per
// sample, RHS and Jacobian evaluations per sample, and their ratio.
//
// It also times the trajectory writer alone: the rows of one run, caught in
// memory, written again to a file by a TrajectoryWriter with nothing else
// running. That is the floor the output thread puts under a whole run: with
// outputs on, a run cannot end before its writer has formatted every row.
//
//   arcmas_bench --llm-host [--repeats N]
//
// The host's cost of an LLM call: Case IIB with metrics-only outputs (the
// cassette still written) under arc_mas (PI agents at the sample period),
// rule_mas (rule agents at the 60 s poll) and llm_mas_b (LLM agents at the
// same poll, answered by the in-process stand-in), interleaved in each of N
// repeats. llm_mas_b and rule_mas poll the same agents at the same instants
// on the same rule laws; what the first adds per call (prompt rendering,
// the request's text, its hash, the cassette line, the stand-in's answer
// and reading it back) is their difference over the number of calls, in
// wall and in CPU time; the host's share is that less the CPU time the
// stand-in alone takes to answer the same requests (read back from the
// cassette and sent to a fresh instance of it), and of that the share of
// the simulation thread (the rest is the cassette's writer thread: its
// hash and its writes). The ratios to arc_mas, measured in the same
// process, make the figures comparable across loads of the machine.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <string_view>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include <fmt/format.h>

#include "run/experiment.hpp"
#include "plugin/plugin_loader.hpp"
#include "config/run_config.hpp"
#include "output/recorder.hpp"
#include "output/run_directory.hpp"
#include "output/trajectory_writer.hpp"
#include "sim/plant_replay.hpp"
#include "sim/simulation.hpp"
#include "llm/request_text.hpp"
#include "plugin/plugin_instance.hpp"

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct Figures {
  double run_s{0}, quiet_s{0}, integrator_s{0}, writer_s{0};
  long samples{0};
  std::string method;
  arcmas::SolverStats run_stats, integrator_stats;
};

// The trajectory rows of a run, kept in memory; every other record dropped.
class RowCapture final : public arcmas::Recorder {
 public:
  void begin_trajectory(const std::vector<std::string>& columns, std::size_t n_winners,
                        const std::vector<std::string>& elements) override {
    columns_ = columns;
    n_winners_ = n_winners;
    elements_ = elements;
  }
  void trajectory_row(const double* values, const int32_t* winners) override {
    values_.insert(values_.end(), values, values + (columns_.size() - n_winners_));
    winners_.insert(winners_.end(), winners, winners + n_winners_);
    ++rows_;
  }
  void agent_record(std::size_t, std::string_view) override {}
  void begin_agents(const std::vector<std::string>&) override {}
  void orchestrator_record(std::string_view) override {}
  void begin_supervisor() override {}
  void supervisor_record(std::string_view) override {}
  void begin_controller() override {}
  void controller_record(std::string_view) override {}
  void tick() override {}
  void flush() override {}

  /** Seconds to write every caught row to a file in @p dir, compressed and
   *  rounded as @p outputs says. */
  double write_all(const std::filesystem::path& dir, const arcmas::OutputConfig& outputs) const {
    if (outputs.level == arcmas::OutputConfig::Level::metrics) return 0;  // no trajectory written
    const auto file = dir / arcmas::output_file_name(outputs, "writer-alone.csv");
    const auto t0 = std::chrono::steady_clock::now();
    {
      arcmas::TrajectoryWriter w(file, columns_, n_winners_, elements_, nullptr, outputs.compression_level,
                                 outputs.significant_digits);
      const std::size_t nv = columns_.size() - n_winners_;
      for (std::size_t r = 0; r < rows_; ++r) w.row(values_.data() + r * nv, winners_.data() + r * n_winners_);
      w.flush();
    }
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

 private:
  std::vector<std::string> columns_, elements_;
  std::size_t n_winners_{0}, rows_{0};
  std::vector<double> values_;
  std::vector<int32_t> winners_;
};

// The run document with @p method (empty: the scenario's own solver); the
// fixed-step keys are dropped when switching to an adaptive method.
arcmas::Document document(const std::string& scenario, const std::string& architecture, const std::string& method,
                          const std::vector<std::string>& overrides) {
  arcmas::Document doc = arcmas::build_run_document(scenario, architecture, overrides, {});
  if (method.empty()) return doc;
  nlohmann::json& solver = doc.json["solver"];
  solver["method"] = method;
  if (!arcmas::is_fixed_step_method(method))
    for (const char* key : {"step", "substeps"}) solver.erase(key);
  if (method != "arkode_erk_fixed") solver.erase("tableau");
  return doc;
}

Figures measure(const std::string& scenario, const std::string& architecture, const std::string& solver,
                const std::vector<std::string>& overrides, int repeats) {
  using clock = std::chrono::steady_clock;
  Figures f;
  std::vector<double> runs, quiet, integ, writer;
  // One folder per process: two benchmarks at once must not share one.
  const auto out = std::filesystem::temp_directory_path() / ("arcmas-bench-run-" + std::to_string(::getpid()));
  // The rows the writer is timed on: one untimed run's.
  RowCapture rows;
  arcmas::OutputConfig outputs;
  {
    arcmas::Document doc = document(scenario, architecture, solver, overrides);
    arcmas::RunConfig config = arcmas::read_run_config(doc);
    arcmas::PluginLoader loader;
    arcmas::Simulation sim(doc, config, loader);
    sim.run(&rows);
    outputs = config.outputs;
  }
  std::filesystem::create_directories(out);
  for (int i = 0; i < repeats; ++i) {
    arcmas::Document doc = document(scenario, architecture, solver, overrides);
    arcmas::RunConfig config = arcmas::read_run_config(doc);
    arcmas::PluginLoader loader;
    arcmas::Simulation sim(doc, config, loader);
    sim.keep_command_history(true);
    arcmas::RunDirectory dir(out, true, {{"status", "running"}, {"engine", {{"name", "arcmas"}}}});
    dir.set_outputs(config.outputs);
    const auto t0 = clock::now();
    auto stats = sim.run(&dir);
    runs.push_back(std::chrono::duration<double>(clock::now() - t0).count());
    f.samples = stats.samples;
    f.run_stats = stats.solver;
    const auto t1 = clock::now();
    f.integrator_stats = arcmas::replay_plant(sim, config.solver);
    f.method = config.solver.method;
    integ.push_back(std::chrono::duration<double>(clock::now() - t1).count());

    // The same run with every output off (metrics still computed).
    arcmas::Document doc2 = document(scenario, architecture, solver, overrides);
    arcmas::RunConfig config2 = arcmas::read_run_config(doc2);
    arcmas::PluginLoader loader2;
    arcmas::Simulation sim2(doc2, config2, loader2);
    const auto t2 = clock::now();
    sim2.run(nullptr);
    quiet.push_back(std::chrono::duration<double>(clock::now() - t2).count());

    writer.push_back(rows.write_all(out, outputs));
  }
  std::filesystem::remove_all(out);
  f.run_s = median(runs);
  f.integrator_s = median(integ);
  f.quiet_s = median(quiet);
  f.writer_s = median(writer);
  return f;
}

/** Process CPU time [s]: the runs are single-threaded, and CPU time moves
 *  less than wall time on a machine shared with other work. */
double cpu_now_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/** The calling thread's CPU time [s]: the simulation's, whose polls run on
 *  it, without the cassette's writer thread. */
double thread_cpu_now_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

struct HostRun {
  double wall_s{0}, cpu_s{0};
  double sim_cpu_s{0};  // of it, the simulation thread's
  double llm_calls{0};
  double stand_in_cpu_s{0};  // the stand-in alone on the run's requests
};

/** CPU seconds the stand-in alone takes to answer every request the
 *  cassette @p cassette (format 1) recorded, sent to a fresh instance of it
 *  as the host sent them (canonical text, the timeout added). */
double stand_in_cpu_s(const std::filesystem::path& cassette, const std::vector<std::string>& plugin_path) {
  std::vector<std::string> sent;
  std::ifstream in(cassette);
  for (std::string line; std::getline(in, line);) {
    const auto call = nlohmann::json::parse(line);
    sent.push_back(arcmas::RequestText(call.at("request")).with_timeout(30.0));
  }
  arcmas::PluginLoader loader;
  for (const auto& dir : plugin_path) loader.add_search_dir(dir);
  arcmas::Document params = arcmas::load_yaml_text("llm_backends:\n  operator: {}\n", "bench.yaml");
  arcmas::LlmInstance stand_in(loader.load("emulated", ARCMAS_KIND_LLM), params, "/llm_backends/operator",
                               nlohmann::json{{"name", "operator"}, {"seed", 11}});
  const double c0 = cpu_now_s();
  for (const auto& request : sent) (void)stand_in.complete(request);
  return cpu_now_s() - c0;
}

/** One metrics-only run of Case IIB under @p architecture, its cassette
 *  written to @p dir. */
HostRun host_run(const std::string& architecture, const std::filesystem::path& dir) {
  const std::string cases = ARCMAS_SOURCE_DIR "/scenarios/cowbarn/";
  arcmas::Document doc = arcmas::build_run_document(cases + "case_iib.yaml", cases + architecture + ".yaml",
                                                    {"outputs.level=metrics"}, {});
  arcmas::RunConfig config = arcmas::read_run_config(doc);
  arcmas::PluginLoader loader;
  HostRun r;
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = cpu_now_s(), s0 = thread_cpu_now_s();
  {
    arcmas::Simulation sim(doc, config, loader);
    if (sim.uses_llm()) sim.record_llm_calls(dir / "calls.jsonl");
    sim.run(nullptr);
    sim.close_llm_calls();
    r.llm_calls = sim.metrics().value("llm_calls", 0.0);
  }
  r.cpu_s = cpu_now_s() - c0;
  r.sim_cpu_s = thread_cpu_now_s() - s0;
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (r.llm_calls > 0) r.stand_in_cpu_s = stand_in_cpu_s(dir / "calls.jsonl", config.plugin_path);
  return r;
}

/** The machine's load average (1, 5, 15 min), said with the figures: on a
 *  shared machine they mean little without it. */
std::string load_average() {
  std::ifstream in("/proc/loadavg");
  std::string one, five, fifteen;
  in >> one >> five >> fifteen;
  return one.empty() ? "unknown" : one + " " + five + " " + fifteen;
}

int llm_host(int repeats) {
  const auto dir = std::filesystem::temp_directory_path() / "arcmas-bench-llm-host";
  std::filesystem::create_directories(dir);
  const std::vector<std::string> architectures{"arc_mas", "rule_mas", "llm_mas_b"};
  std::vector<std::vector<double>> wall(3), cpu(3), sim_cpu(3);
  std::vector<double> backend;
  double calls = 0;
  const std::string load_before = load_average();
  host_run("llm_mas_b", dir);  // warm: plugins and prompt files in the page cache
  for (int k = 0; k < repeats; ++k)
    for (std::size_t a = 0; a < architectures.size(); ++a) {
      const HostRun r = host_run(architectures[a], dir);
      wall[a].push_back(r.wall_s);
      cpu[a].push_back(r.cpu_s);
      sim_cpu[a].push_back(r.sim_cpu_s);
      if (r.llm_calls > 0) {
        calls = r.llm_calls;
        backend.push_back(r.stand_in_cpu_s);
      }
    }
  std::filesystem::remove_all(dir);
  fmt::print("Case IIB, metrics-only outputs (cassette written), median of {} interleaved runs each\n", repeats);
  fmt::print("load average {} before, {} after, on {} cores\n\n", load_before, load_average(),
             std::max(1L, sysconf(_SC_NPROCESSORS_ONLN)));
  fmt::print("{:<10} {:>9} {:>9} {:>11} {:>10}\n", "arch", "wall [s]", "cpu [s]", "wall/arc", "cpu/arc");
  std::vector<double> w(3), c(3), sc(3);
  for (std::size_t a = 0; a < architectures.size(); ++a) {
    w[a] = median(wall[a]);
    c[a] = median(cpu[a]);
    sc[a] = median(sim_cpu[a]);
    fmt::print("{:<10} {:>9.4f} {:>9.4f} {:>11.2f} {:>10.2f}\n", architectures[a], w[a], c[a], w[a] / w[0], c[a] / c[0]);
  }
  if (calls <= 0) {
    fmt::print(stderr, "error: llm_mas_b made no LLM call\n");
    return 1;
  }
  fmt::print("\nLLM calls per run: {:.0f}\n", calls);
  const double in_backend = median(backend);
  fmt::print("an LLM call's cost (llm_mas_b - rule_mas, over the calls): {:.1f} us wall, {:.1f} us cpu\n",
             1e6 * (w[2] - w[1]) / calls, 1e6 * (c[2] - c[1]) / calls);
  fmt::print("  of it the stand-in's own answer (the recorded requests sent to it alone): {:.1f} us cpu\n",
             1e6 * in_backend / calls);
  fmt::print("  the host's work per LLM call (the rest): {:.1f} us cpu\n", 1e6 * (c[2] - c[1] - in_backend) / calls);
  fmt::print("    of it on the simulation thread: {:.1f} us cpu (the rest on the cassette's writer thread)\n",
             1e6 * (sc[2] - sc[1] - in_backend) / calls);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario = ARCMAS_SOURCE_DIR "/scenarios/cowbarn/mixed_4day.yaml";
  std::string architecture = ARCMAS_SOURCE_DIR "/scenarios/cowbarn/arc.yaml";
  int repeats = 5;
  std::vector<std::string> solvers;  // empty: the scenario's own
  std::vector<std::string> positional;
  std::vector<std::string> overrides;  // --set key=value, e.g. outputs.compression=gzip
  bool llm_host_mode = false;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      fmt::print(
          "usage: arcmas_bench [SCENARIO ARCHITECTURE] [--repeats N] [--solver METHOD]... [--set KEY=VALUE]...\n"
          "Times a whole run (outputs on) against an integrator-only loop over the same\n"
          "inputs, with the scenario's solver or each METHOD given (arkode_erk,\n"
          "arkode_erk_fixed, cvode_bdf, rk4), and prints medians of N repeats (default 5).\n"
          "--set applies a run override, e.g. outputs.compression=gzip.\n"
          "\n"
          "usage: arcmas_bench --llm-host [--repeats N]\n"
          "Times Case IIB (metrics only) under arc_mas, rule_mas and llm_mas_b with the\n"
          "stand-in, and prints the host's work per LLM call and the ratios to arc_mas.\n");
      return 0;
    }
    if (a == "--llm-host") {
      llm_host_mode = true;
      continue;
    }
    if (a == "--repeats" && i + 1 < argc) {
      repeats = std::max(1, std::stoi(argv[++i]));
      continue;
    }
    if (a == "--set" && i + 1 < argc) {
      overrides.push_back(argv[++i]);
      continue;
    }
    if (a == "--solver" && i + 1 < argc) {
      solvers.push_back(argv[++i]);
      continue;
    }
    positional.push_back(a);
  }
  if (llm_host_mode) {
    try {
      return llm_host(repeats);
    } catch (const std::exception& e) {
      fmt::print(stderr, "error: {}\n", e.what());
      return 1;
    }
  }
  if (positional.size() == 2) {
    scenario = positional[0];
    architecture = positional[1];
  } else if (!positional.empty()) {
    fmt::print(stderr, "usage: arcmas_bench [SCENARIO ARCHITECTURE] [--repeats N]\n");
    return 2;
  }
  try {
    fmt::print("scenario {}\narchitecture {}\nmedian of {} runs each\n\n", scenario, architecture, repeats);
    fmt::print("{:<16} {:>8} {:>8} {:>9} {:>10} {:>9} {:>10} {:>8} {:>8} {:>8} {:>9} {:>10}\n", "solver", "samples",
               "run [s]", "us/sample", "no-out [s]", "integ [s]", "writer [s]", "RHS/smp", "Jac/smp", "run/int",
               "noout/int", "writer/int");
    if (solvers.empty()) solvers.push_back("");
    for (const std::string& solver : solvers) {
      Figures f = measure(scenario, architecture, solver, overrides, repeats);
      const double n = static_cast<double>(f.samples);
      fmt::print("{:<16} {:>8} {:>8.4f} {:>9.3f} {:>10.4f} {:>9.4f} {:>10.4f} {:>8.2f} {:>8.3f} {:>8.2f} {:>9.2f} {:>10.2f}\n",
                 f.method, f.samples, f.run_s, 1e6 * f.run_s / n, f.quiet_s, f.integrator_s, f.writer_s,
                 static_cast<double>(f.run_stats.rhs_evals) / n, static_cast<double>(f.run_stats.jac_evals) / n,
                 f.run_s / f.integrator_s, f.quiet_s / f.integrator_s, f.writer_s / f.integrator_s);
    }
    fmt::print(
        "\nus/sample: whole run with outputs on; run/int: its ratio to the integrator-only loop;\n"
        "no-out: the same run with every output off;\n"
        "writer: the trajectory writer alone, on the same rows (a floor under run [s]).\n"
        "For scale (measured elsewhere, not here): a Python solve_ivp loop is about 80 us/sample.\n");
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
  return 0;
}
