#include "design/chain_facts.hpp"

#include <fmt/format.h>

#include "sim/assembly.hpp"

namespace arcmas::design {

const char* priority_name(Priority p) {
  switch (p) {
    case Priority::safety: return "safety";
    case Priority::comfort: return "comfort";
    case Priority::economics: return "economics";
    case Priority::none: break;
  }
  return "none";
}

Priority parse_priority(const std::string& text) {
  if (text == "safety") return Priority::safety;
  if (text == "comfort") return Priority::comfort;
  if (text == "economics") return Priority::economics;
  return Priority::none;
}

std::string ChainStage::member_pointer(std::size_t i) const {
  if (selector == "min" || selector == "max") return fmt::format("{}/{}/{}", pointer, selector, i);
  if (selector == "direct" || selector == "init") return pointer + "/" + selector;
  return pointer;
}

const ChainAgent* ChainFacts::agent(const std::string& name) const {
  for (const auto& a : agents)
    if (a.name == name) return &a;
  return nullptr;
}

namespace {

std::optional<double> number_at(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return std::nullopt;
  return it->get<double>();
}

}  // namespace

ChainFacts read_chain_facts(const Assembly& assembly, const Document& doc) {
  ChainFacts f;
  const auto& config = assembly.config;
  f.arbiter = config.arbiter.plugin;
  f.arbiter_pointer = config.arbiter.pointer;
  f.controller = config.arbiter_is_controller;
  f.has_network = !f.controller && assembly.network.is_object() && !assembly.network.empty();

  for (const auto& slot : assembly.agents) {
    ChainAgent a;
    a.name = slot.config.name;
    a.mv = slot.config.mv;
    a.plugin = slot.config.plugin;
    a.pointer = slot.config.pointer;
    a.cv = slot.cv;
    const nlohmann::json::json_pointer priority(a.pointer + "/priority");
    if (doc.json.contains(priority) && doc.json.at(priority).is_string())
      a.priority = parse_priority(doc.json.at(priority).get<std::string>());
    const nlohmann::json::json_pointer rate(a.pointer + "/params/rate_max");
    if (doc.json.contains(rate) && doc.json.at(rate).is_number()) a.rate_max = doc.json.at(rate).get<double>();
    const nlohmann::json::json_pointer kc(a.pointer + "/params/Kc");
    if (doc.json.contains(kc) && doc.json.at(kc).is_number()) a.kc = doc.json.at(kc).get<double>();
    // A constraint defender says which side it defends, its envelope and
    // the range its requests lie in (rule_law.hpp, describe_envelope).
    const nlohmann::json d = slot.instance->describe();
    if (const auto c = d.find("constraint"); c != d.end() && c->is_string()) {
      if (*c == "lower") a.constraint = Side::lower;
      if (*c == "upper") a.constraint = Side::upper;
    }
    a.u_idle = number_at(d, "u_idle");
    a.u_saturate = number_at(d, "u_saturate");
    if (const auto r = d.find("request_range");
        r != d.end() && r->is_array() && r->size() == 2 && (*r)[0].is_number() && (*r)[1].is_number())
      a.request_range = std::make_pair((*r)[0].get<double>(), (*r)[1].get<double>());
    f.agents.push_back(std::move(a));
  }
  if (!f.has_network) return f;

  for (std::size_t m = 0; m < assembly.input_names.size(); ++m) {
    const auto it = assembly.network.find(assembly.input_names[m]);
    if (it == assembly.network.end() || !it->is_array()) continue;
    ChainMv mv;
    mv.name = assembly.input_names[m];
    mv.pointer = fmt::format("{}/params/mvs/{}", f.arbiter_pointer, escape_pointer_segment(mv.name));
    if (m < assembly.inputs.size()) {
      const InputInfo& in = assembly.inputs[m];
      mv.unit = in.signal.unit;
      if (in.range_given) mv.range = std::make_pair(in.min, in.max);
    }
    if (m < assembly.final_clips.size()) mv.final_clip = assembly.final_clips[m];
    for (const auto& st : *it) {
      if (!st.is_object() || !st.contains("stage") || !st.at("stage").is_number_integer()) continue;
      ChainStage s;
      s.index = st.at("stage").get<int>();
      s.selector = st.value("selector", std::string{});
      for (const auto& member : st.value("members", nlohmann::json::array()))
        if (member.is_string()) s.members.push_back(member.get<std::string>());
      s.lo = number_at(st, "lo");
      s.hi = number_at(st, "hi");
      s.value = number_at(st, "value");
      s.pointer = fmt::format("{}/{}", mv.pointer, s.index);
      mv.stages.push_back(std::move(s));
    }
    f.mvs.push_back(std::move(mv));
  }
  return f;
}

}  // namespace arcmas::design
