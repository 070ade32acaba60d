// What the tier tests share: an Assembly built from the shipped scenario
// files with the run's initial state beside it, a recorder that keeps
// everything written to it, and a way to hand one instant's events to the
// tiers that own them.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "config/document.hpp"
#include "config/run_config.hpp"
#include "plant/plant_system.hpp"
#include "plant/profile.hpp"
#include "plugin/plugin_instance.hpp"
#include "output/recorder.hpp"
#include "plugin/plugin_loader.hpp"
#include "run/experiment.hpp"
#include "sim/assembly.hpp"
#include "sim/event_queue.hpp"
#include "sim/run_state.hpp"
#include "sim/tier.hpp"
#include "test_support.hpp"

namespace arcmas::test {

/** A scenario and an architecture of scenarios/cowbarn, assembled. */
struct AssembledRun {
  AssembledRun(const std::string& scenario_name, const std::string& architecture,
               const std::vector<std::string>& overrides = {})
      : doc(build_run_document(scenario(scenario_name), scenario(architecture), overrides, {})),
        config(read_run_config(doc)),
        assembly(std::make_unique<Assembly>(doc, config, loader)),
        state(initial_run_state(*assembly)) {}
  Document doc;
  RunConfig config;
  PluginLoader loader;
  std::unique_ptr<Assembly> assembly;
  RunState state;

  std::size_t agent(const std::string& name) const { return assembly->index_of_agent(name); }
  std::size_t signal(const std::string& name) const {
    const auto& n = assembly->signal_names;
    for (std::size_t i = 0; i < n.size(); ++i)
      if (n[i] == name) return i;
    throw std::out_of_range("no signal " + name);
  }
  int element(const std::string& name) const {
    const auto& e = assembly->elements;
    for (std::size_t i = 0; i < e.size(); ++i)
      if (e[i] == name) return static_cast<int>(i);
    return -1;
  }
};

/** The barn plant (two states, two MVs, four disturbances) without any
 *  scenario: its disturbances are the profiles given, in the plant's order
 *  (T_out, n_cows, and the two others). */
struct HandBuiltPlant {
  explicit HandBuiltPlant(const std::vector<nlohmann::json>& disturbances)
      : doc(load_yaml_text("plant:\n  params: {P_h: 50000, UA: 2000, Q_min: 0.1}\n", "test.yaml")),
        plant(loader.load("cowbarn", ARCMAS_KIND_PLANT), doc, "/plant/params",
              nlohmann::json{{"name", "cowbarn"}, {"seed", 1}, {"sample_period_s", 2.0}}) {
    std::vector<const Profile*> d;
    for (std::size_t j = 0; j < disturbances.size(); ++j) {
      profiles.push_back(Profile::parse(disturbances[j], "/d" + std::to_string(j)));
      d.push_back(profiles.back().get());
    }
    system = std::make_unique<PlantSystem>(plant, 2, std::vector<double>{20.0, 0.0}, d, false);
    system->set_commands({50.0, 0.0});
  }
  PluginLoader loader;
  Document doc;
  PlantInstance plant;
  std::vector<std::unique_ptr<Profile>> profiles;
  std::unique_ptr<PlantSystem> system;
};

/** Keeps what a run writes. */
class KeepingRecorder final : public Recorder {
 public:
  void begin_trajectory(const std::vector<std::string>& c, std::size_t n, const std::vector<std::string>& e) override {
    header = c;
    n_labels = n;
    elements = e;
  }
  void trajectory_row(const double* values, const int32_t* labels) override {
    rows.emplace_back(values, values + header.size() - n_labels);
    row_labels.emplace_back(labels, labels + n_labels);
  }
  void begin_agents(const std::vector<std::string>& names) override { agent_names = names; }
  void agent_record(std::size_t i, std::string_view line) override { agent_lines[i].emplace_back(line); }
  void orchestrator_record(std::string_view line) override { orchestrator_lines.emplace_back(line); }
  void begin_supervisor() override { supervisor_begun = true; }
  void supervisor_record(std::string_view line) override { supervisor_lines.emplace_back(line); }
  void begin_controller() override { controller_begun = true; }
  void controller_record(std::string_view line) override { controller_lines.emplace_back(line); }
  void tick() override {}
  void flush() override {}

  std::vector<std::string> header, elements, agent_names;
  std::size_t n_labels{0};
  std::vector<std::vector<double>> rows;
  std::vector<std::vector<int32_t>> row_labels;
  std::map<std::size_t, std::vector<std::string>> agent_lines;
  std::vector<std::string> orchestrator_lines, supervisor_lines, controller_lines;
  bool supervisor_begun{false}, controller_begun{false};
};

/** Pops every event due at the queue's next time and hands it to @p tier
 *  (all events in the queue must be that tier's); returns that time. */
inline SimTime handle_instant(EventQueue& q, Tier& tier) {
  const SimTime t = q.next_time();
  while (!q.empty() && q.next_time() == t) {
    const Event e = q.pop();
    tier.handle(e, q);
  }
  return t;
}

/** The times of the events in @p q before @p until, popped (periodic
 *  events re-arm, so the queue is never emptied). */
inline std::vector<SimTime> event_times(EventQueue& q, SimTime until) {
  std::vector<SimTime> out;
  while (!q.empty() && q.next_time() < until) out.push_back(q.pop().t_us);
  return out;
}

}  // namespace arcmas::test
