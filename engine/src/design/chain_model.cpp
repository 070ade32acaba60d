#include "design/chain_model.hpp"

#include <algorithm>
#include <cmath>

#include "design/linear_model.hpp"
#include "design/operating_point.hpp"

namespace arcmas::design {

std::optional<ChainLinearModel> chain_model(const std::filesystem::path& scenario, const ChainFacts& facts,
                                            std::string& why) {
  const OperatingPoint point = OperatingPoint::of_scenario(scenario, {});
  ChainLinearModel m;
  m.point = "the scenario's initial state";
  for (const auto& input : point.inputs()) m.mvs.push_back(input.name);
  LinearisationOptions options;
  options.lags = false;
  for (const auto& a : facts.agents) {
    const bool state = std::any_of(point.states().begin(), point.states().end(),
                                   [&](const PointValue& s) { return s.name == a.cv; });
    if (state && std::find(options.outputs.begin(), options.outputs.end(), a.cv) == options.outputs.end())
      options.outputs.push_back(a.cv);
  }
  if (options.outputs.empty()) return m;  // no agent's pair to check
  m.cvs = options.outputs;
  const LinearModel model = linearise(point, options);
  Eigen::MatrixXd gain;
  try {
    gain = model.steady_state_gain();
  } catch (const LinearModelError& e) {
    why = e.what();
    return std::nullopt;
  }
  for (std::size_t i = 0; i < m.cvs.size(); ++i) {
    const std::size_t out = model.output_index(m.cvs[i]);
    std::vector<double> g, tau;
    for (std::size_t j = 0; j < m.mvs.size(); ++j) {
      const std::size_t in = model.input_index(m.mvs[j]);
      g.push_back(gain(static_cast<Eigen::Index>(out), static_cast<Eigen::Index>(in)));
      double t63 = std::nan("");
      if (g.back() != 0.0) {
        try {
          t63 = model.step_features(in, out).t63_s;
        } catch (const LinearModelError&) {
          // no settled response: the rate rule skips the pair
        }
      }
      tau.push_back(t63);
    }
    m.gain.push_back(std::move(g));
    m.tau_s.push_back(std::move(tau));
    for (const auto& s : point.states())
      if (s.name == m.cvs[i]) m.cv_values.push_back(s.value);
  }
  return m;
}

}  // namespace arcmas::design
