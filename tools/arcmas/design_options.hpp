// What the design commands share on the command line: the operating point
// (--at), the pairs (--pair) and the SIMC rule (--tau-c), declared once and
// read into the design floor's types once.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "design/operating_point.hpp"
#include "design/plant_analysis.hpp"
#include "design/simc.hpp"

namespace arcmas::cli {

/** The text as given; read() turns it into the design floor's types. */
struct PointOptions {
  std::vector<std::string> at, pairs;
  std::string tau_c{"paper"};

  struct Read {
    std::vector<design::HeldValue> at;
    std::vector<design::PairRequest> pairs;
    design::TauCRule rule;
  };
  /** std::invalid_argument naming the text that does not read. */
  Read read() const {
    Read r;
    for (const auto& a : at) r.at.push_back(design::HeldValue::parse(a));
    for (const auto& p : pairs) r.pairs.push_back(design::PairRequest::parse(p));
    r.rule = design::TauCRule::parse(tau_c);
    return r;
  }
};

inline void add_at_option(CLI::App* cmd, PointOptions& o) {
  cmd->add_option("--at", o.at,
                  "Hold an MV or a disturbance at a value, NAME=VALUE (repeatable); the plant's states are then "
                  "solved for the steady state. Without --at: the scenario's initial state")
      ->expected(1)
      ->take_all();
}

/** @p help says what the command does with each pair. */
inline CLI::Option* add_pair_option(CLI::App* cmd, PointOptions& o, const std::string& help) {
  return cmd->add_option("--pair", o.pairs, help)->expected(1)->take_all();
}

inline void add_tau_c_option(CLI::App* cmd, std::string& rule) {
  cmd->add_option("--tau-c", rule,
                  "Closed-loop time constant for SIMC: 'paper' (tau_c + theta = 0.6 tau, the default), 'skogestad' "
                  "(tau_c = theta) or a duration such as '120 s'");
}

}  // namespace arcmas::cli
