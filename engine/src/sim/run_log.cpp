#include "sim/run_log.hpp"

#include "output/json_line.hpp"

namespace arcmas {

RunLog::RunLog(const Assembly& assembly, const RunState& state, Recorder& recorder)
    : a_(assembly),
      s_(state),
      rec_(recorder),
      agents_(assembly.agents.size()),
      logged_winners_(assembly.input_names.size(), -2) {}

void RunLog::agent(SimTime t, std::size_t i, bool won) {
  const AgentSlot& a = a_.agents[i];
  AgentLog& l = agents_[i];
  const int32_t mode = s_.modes[i];
  const bool due = a.log_every_poll || l.last < 0 || t - l.last >= a.config.log_period || mode != l.mode ||
                   won != l.won;
  if (!due || t < 0) return;
  JsonLine& line = line_.reset();
  line.number("t", to_seconds(t)).number("u", s_.proposals[i]).boolean("won", won);
  if (!s_.mode_names[i].empty()) line.string("mode", s_.mode_names[i]);
  else if (mode >= 0) line.number("mode", mode);
  line.raw("detail", a.instance->record());
  rec_.agent_record(i, line.str());
  l.last = t;
  l.mode = mode;
  l.won = won;
}

void RunLog::orchestrator(SimTime t) {
  if (t < 0) return;
  const bool due = s_.winners != logged_winners_ || orchestrator_last_ < 0 ||
                   t - orchestrator_last_ >= a_.config.arbiter.log_period;
  if (!due) return;
  const auto& mvs = a_.input_names;
  JsonLine& line = line_.reset();
  line.number("t", to_seconds(t));
  if (!a_.agents.empty()) {
    line.begin_object("proposals");
    for (std::size_t i = 0; i < a_.agents.size(); ++i) line.number(a_.agents[i].config.name, s_.proposals[i]);
    line.end_object();
  }
  line.begin_object("mv");
  for (std::size_t i = 0; i < mvs.size(); ++i) line.number(mvs[i], s_.mv[i]);
  line.end_object().begin_object("winners");
  for (std::size_t i = 0; i < mvs.size(); ++i) {
    const int32_t w = s_.winners[i];
    if (w >= 0 && static_cast<std::size_t>(w) < a_.elements.size())
      line.string(mvs[i], a_.elements[static_cast<std::size_t>(w)]);
    else
      line.null(mvs[i]);
  }
  line.end_object().raw("detail", a_.arbiter->record());
  rec_.orchestrator_record(line.str());
  logged_winners_ = s_.winners;
  orchestrator_last_ = t;
}

void RunLog::controller(SimTime t) {
  if (t < 0) return;
  JsonLine& line = line_.reset();
  line.number("t", to_seconds(t)).begin_object("mv");
  for (std::size_t i = 0; i < a_.input_names.size(); ++i) line.number(a_.input_names[i], s_.mv[i]);
  line.end_object().raw("detail", a_.arbiter->record());
  rec_.controller_record(line.str());
}

}  // namespace arcmas
