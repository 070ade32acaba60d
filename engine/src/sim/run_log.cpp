#include "sim/run_log.hpp"

#include "output/json_line.hpp"
#include "sim/mv_bounds.hpp"

namespace arcmas {

RunLog::RunLog(const std::vector<AgentSlot>& agents, const std::vector<std::string>& mvs,
               const std::vector<std::string>& elements, const ArbiterInstance& arbiter, SimTime log_period,
               const RunState& state, Recorder& recorder)
    : agent_slots_(agents),
      mvs_(mvs),
      elements_(elements),
      arbiter_(arbiter),
      log_period_(log_period),
      s_(state),
      rec_(recorder),
      agents_(agents.size()),
      logged_winners_(mvs.size(), -2) {}

void RunLog::agent(SimTime t, std::size_t i, bool won) {
  const AgentSlot& a = agent_slots_[i];
  AgentLog& l = agents_[i];
  const int32_t mode = s_.modes[i];
  // A win is tied when the request equalled the bound (the final clip's or
  // the plant's range) the MV would have sat on anyway.
  const int32_t tied = won && a.mv < s_.tied.size() ? s_.tied[a.mv] : kTiedNone;
  const bool due = a.log_every_poll || l.last < 0 || t - l.last >= a.config.log_period || mode != l.mode ||
                   won != l.won || tied != l.tied;
  if (!due || t < 0) return;
  JsonLine& line = line_.reset();
  line.number("t", to_seconds(t)).number("u", s_.proposals[i]).boolean("won", won);
  if (const char* bound = tied_name(tied)) line.string("tied_with", bound);
  if (!s_.mode_names[i].empty())
    line.string("mode", s_.mode_names[i]);
  else if (mode >= 0)
    line.number("mode", mode);
  line.raw("detail", a.instance->record());
  rec_.agent_record(i, line.str());
  l.last = t;
  l.mode = mode;
  l.won = won;
  l.tied = tied;
}

void RunLog::orchestrator(SimTime t) {
  if (t < 0) return;
  const bool due = s_.winners != logged_winners_ || s_.tied != logged_tied_ || orchestrator_last_ < 0 ||
                   t - orchestrator_last_ >= log_period_;
  if (!due) return;
  const auto& mvs = mvs_;
  JsonLine& line = line_.reset();
  line.number("t", to_seconds(t));
  if (!agent_slots_.empty()) {
    line.begin_object("proposals");
    for (std::size_t i = 0; i < agent_slots_.size(); ++i) line.number(agent_slots_[i].config.name, s_.proposals[i]);
    line.end_object();
  }
  line.begin_object("mv");
  for (std::size_t i = 0; i < mvs.size(); ++i) line.number(mvs[i], s_.mv[i]);
  line.end_object().begin_object("winners");
  for (std::size_t i = 0; i < mvs.size(); ++i) {
    const int32_t w = s_.winners[i];
    if (w >= 0 && static_cast<std::size_t>(w) < elements_.size())
      line.string(mvs[i], elements_[static_cast<std::size_t>(w)]);
    else
      line.null(mvs[i]);
  }
  line.end_object();
  // Only the MVs whose winner's request equalled a bound; none: no key.
  bool any_tied = false;
  for (std::size_t i = 0; i < s_.tied.size() && i < mvs.size(); ++i) {
    const char* bound = tied_name(s_.tied[i]);
    if (!bound) continue;
    if (!any_tied) line.begin_object("tied_with");
    any_tied = true;
    line.string(mvs[i], bound);
  }
  if (any_tied) line.end_object();
  line.raw("detail", arbiter_.record());
  rec_.orchestrator_record(line.str());
  logged_winners_ = s_.winners;
  logged_tied_ = s_.tied;
  orchestrator_last_ = t;
}

void RunLog::controller(SimTime t) {
  if (t < 0) return;
  JsonLine& line = line_.reset();
  line.number("t", to_seconds(t)).begin_object("mv");
  for (std::size_t i = 0; i < mvs_.size(); ++i) line.number(mvs_[i], s_.mv[i]);
  line.end_object().raw("detail", arbiter_.record());
  rec_.controller_record(line.str());
}

}  // namespace arcmas
