// What the chain check knows of an architecture on its plant: per MV the
// plant's range and the stages of the orchestrator's network, per agent its
// MV, CV, priority class and, when its operator describes them, the side
// it defends and the range of its requests. Read once from an assembled
// run (read_chain_facts), or written by hand in a test.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "config/document.hpp"
#include "sim/final_clip.hpp"

namespace arcmas {
class Assembly;
}

namespace arcmas::design {

/** An agent's optional `priority:` class, lowest first. */
enum class Priority { none,
                      economics,
                      comfort,
                      safety };

/** "safety", "comfort", "economics" or "none". */
const char* priority_name(Priority p);
/** The class of "safety", "comfort" or "economics"; none for anything else. */
Priority parse_priority(const std::string& text);

/** The side of a constraint that is safe: lower (CV >= SP) or upper (CV <= SP). */
enum class Side { lower,
                  upper };

struct ChainAgent {
  std::string name;
  std::string mv;
  std::string plugin;
  std::string pointer;  ///< where it is declared, e.g. "/agents/3"
  std::string cv;       ///< the signal it controls; "" when its operator does not say
  Priority priority{Priority::none};
  /** What a constraint defender (rule, llm) describes of itself. */
  std::optional<Side> constraint;
  std::optional<double> u_idle, u_saturate;
  /** Its slew limit, the `rate_max` of its params [% of the MV's span per
   *  minute]; none when it has no such parameter. */
  std::optional<double> rate_max;
  /** A PI agent's proportional gain, the `Kc` of its params [MV unit per CV
   *  unit]; none when it has no such parameter. */
  std::optional<double> kc;
  /** [lo, hi] every request lies in; none: unbounded (e.g. a PI agent). */
  std::optional<std::pair<double, double>> request_range;
};

struct ChainStage {
  int index{0};
  std::string selector;  ///< init, direct, min, max, clip, rate_limit (or what the orchestrator names)
  std::vector<std::string> members;
  std::optional<double> lo, hi;  ///< a clip's bounds
  std::optional<double> value;   ///< a constant init
  std::string pointer;           ///< the stage in the architecture, e.g. "/orchestrator/params/mvs/u1/2"

  /** Where member @p i is written: ".../min/0" for a MIN or MAX stage,
   *  ".../direct" or ".../init" for the first stage. */
  std::string member_pointer(std::size_t i) const;
};

struct ChainMv {
  std::string name;
  std::string unit;
  /** The plant's declared range; none when its describe() gives none. */
  std::optional<std::pair<double, double>> range;
  std::vector<ChainStage> stages;
  FinalClip final_clip;
  std::string pointer;  ///< its network, e.g. "/orchestrator/params/mvs/u1"
};

struct ChainFacts {
  std::string arbiter;          ///< the orchestrator's or controller's plugin name
  std::string arbiter_pointer;  ///< "/orchestrator" or "/controller"
  bool controller{false};
  /** Whether the orchestrator describes a selector network; without one
   *  the network rules do not apply. */
  bool has_network{false};
  std::vector<ChainAgent> agents;  ///< in declaration order
  std::vector<ChainMv> mvs;        ///< the MVs the network describes, in the plant's order
  /** Where a note about the architecture as a whole is placed. */
  std::string architecture_pointer{"/architecture"};

  const ChainAgent* agent(const std::string& name) const;
};

/** The facts of @p assembly (built from @p doc with FinalClipPolicy::record,
 *  so that every MV's final clip verdict is there). An agent's `priority:`
 *  is read from @p doc, the rest from the plant's, the operators' and the
 *  orchestrator's describe(). */
ChainFacts read_chain_facts(const Assembly& assembly, const Document& doc);

}  // namespace arcmas::design
