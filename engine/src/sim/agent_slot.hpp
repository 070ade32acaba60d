// One operator agent as the run's tiers see it (its config, its MV, its
// plugin instance and what its describe() said), and where an element sits
// in one MV's network. The assembly builds them; the operator, arbitration
// and supervisory tiers read them, and a test may build them by hand.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include "config/run_config.hpp"
#include "plugin/plugin_instance.hpp"

namespace arcmas {

/** One operator agent as the run sees it. */
struct AgentSlot {
  ElementConfig config;
  std::size_t mv{0};  // index of its MV among the plant's inputs
  std::unique_ptr<OperatorInstance> instance;
  bool log_every_poll{false};
  bool concurrent{false};
  bool pooled{false};       // concurrent, and a poll may wait on I/O: polled on the worker pool
  bool reports_mode{true};  // false when its describe() says "reports_mode": false
  std::string cv;           // the signal it controls, when its describe() says ("" otherwise)
  std::string selector;     // its stage's kind in the orchestrator's network ("" when unknown)
  int priority{-1};         // that stage's index in its MV's network (-1 when unknown)
};

/** Where an element (agent, init, loop) sits in one MV's network. */
struct StagePlace {
  int stage{-1};
  std::string selector;
};

}  // namespace arcmas
