// `arcmas design analyse`: a scenario's plant at an operating point, its
// linear model, the steady-state gain and how the loops interact, its poles
// and zeros, and for each chosen (MV, CV) pair a first-order model and its
// SIMC settings:
//   Kp     G(0) of the pair
//   tau    the time the pair's step response on the plant without actuator
//          lags first reaches 1 - 1/e (63.2 %) of its final change: the time
//          constant itself for a first-order pair, an
//          estimate that takes in the lag of a higher-order one
//   theta  the MV's actuator lag as the scenario declares it (the paper's
//          effective-delay convention), with or without --no-lags
// Everything is said at the operating point it was taken at.
#pragma once

#include <complex>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "design/linear_model.hpp"
#include "design/operating_point.hpp"
#include "design/simc.hpp"

namespace arcmas::design {

/** One `--pair MV:CV`. */
struct PairRequest {
  std::string mv, cv;
  /** "u1:C"; std::invalid_argument naming the text otherwise. */
  static PairRequest parse(const std::string& text);
};

struct AnalysisRequest {
  std::filesystem::path scenario;
  std::vector<HeldValue> at;        ///< none: the scenario's initial state
  std::vector<PairRequest> pairs;   ///< the loops to model and tune
  std::vector<std::string> cvs;     ///< the outputs; none: the pairs' CVs, or every plant state without pairs
  bool lags{true};                  ///< the actuator lags in the state-space model (and its poles)
  bool finite_differences{false};   ///< central differences even where the plant has a Jacobian
  TauCRule rule;                    ///< tau_c for the pairs' SIMC settings
};

/** One pair's first-order model and tuning. */
struct PairAnalysis {
  std::string mv, cv;
  std::size_t mv_index{0}, cv_index{0};  ///< column and row of G(0)
  Fopdt model;
  StepFeatures step;                     ///< of the plant without lags
  std::optional<double> relative_gain;   ///< the RGA element of the pair
  PiSettings pi;
};

struct PlantAnalysis {
  AnalysisRequest request;
  OperatingPoint point;
  LinearModel model;     ///< with or without lags, as asked
  Eigen::MatrixXd gain;  ///< G(0): rows the model's outputs, columns its inputs
  Eigen::MatrixXd rga;
  bool rga_pseudo_inverse{false};  ///< G non-square: the RGA of its pseudo-inverse
  double condition_number{0.0}, condition_number_scaled{0.0};
  std::vector<std::complex<double>> poles, zeros;
  std::string zeros_note;  ///< why no zeros were computed, or ""
  std::vector<PairAnalysis> pairs;
  std::optional<double> niederlinski;
  std::string niederlinski_note;  ///< why there is none, or ""
  std::vector<std::string> warnings;

  /** Largest |pole| (or 1): the scale of right_half_plane(). */
  double rate_scale() const;
  nlohmann::json to_json() const;
  /** The readable summary (Markdown), also what analysis.md holds. */
  std::string to_markdown() const;
};

/** The analysis; ConfigError (exit 2 at the CLI) on bad input and on a
 *  result it cannot give: an unknown --at, --pair or --cv name, a singular A
 *  or G(0), a pair that does not settle or cannot be tuned. */
PlantAnalysis analyse_plant(const AnalysisRequest& request);

/** Write analysis.json and analysis.md into @p dir, created if absent. An
 *  existing non-empty @p dir is refused (ConfigError) unless @p force and
 *  it holds nothing but those two files, which are then replaced: files
 *  this command did not write are never touched. */
void write_analysis(const PlantAnalysis& analysis, const std::filesystem::path& dir, bool force);

}  // namespace arcmas::design
