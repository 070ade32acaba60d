#include "design/plant_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include <fmt/format.h>

#include "base/errors.hpp"
#include "design/interaction.hpp"
#include "design/names.hpp"

namespace arcmas::design {

namespace {

using Eigen::Index;
using Eigen::MatrixXd;

Index idx(std::size_t i) { return static_cast<Index>(i); }

// A point counts as steady when no state moves faster than this share of
// its scale per second.
constexpr double kSteadyResidual = 1e-9;

std::string unit_of(const std::string& u) { return u.empty() || u == "-" ? "1" : u; }
// "ppm/%", and "m/(m3/s)" where the denominator is itself a quotient or product.
std::string per(const std::string& num, const std::string& den) {
  const std::string d = unit_of(den);
  return unit_of(num) + "/" + (d.find_first_of("/* ") == std::string::npos ? d : "(" + d + ")");
}

std::string num(double v) { return fmt::format("{:.6g}", v == 0.0 ? 0.0 : v); }  // no "-0"

std::string complex_text(std::complex<double> z) {
  if (z.imag() == 0.0) return num(z.real());
  return fmt::format("{} {} {}i", num(z.real()), z.imag() < 0 ? "-" : "+", num(std::fabs(z.imag())));
}

nlohmann::json matrix_json(const MatrixXd& M) {
  nlohmann::json rows = nlohmann::json::array();
  for (Index r = 0; r < M.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (Index c = 0; c < M.cols(); ++c) row.push_back(M(r, c));
    rows.push_back(row);
  }
  return rows;
}

std::string matrix_text(const MatrixXd& M) {
  std::vector<std::string> rows;
  for (Index r = 0; r < M.rows(); ++r) {
    std::vector<std::string> row;
    for (Index c = 0; c < M.cols(); ++c) row.push_back(num(M(r, c)));
    rows.push_back("[" + fmt::format("{}", fmt::join(row, ", ")) + "]");
  }
  return "[" + fmt::format("{}", fmt::join(rows, ", ")) + "]";
}

// A Markdown table of M with named rows and columns.
std::string table(const std::string& corner, const std::vector<std::string>& rows,
                  const std::vector<std::string>& cols, const MatrixXd& M,
                  const std::vector<std::vector<std::string>>& units = {}) {
  std::string out = fmt::format("| {} | {} |\n|---|", corner, fmt::join(cols, " | "));
  for (std::size_t c = 0; c < cols.size(); ++c) out += "---:|";
  out += "\n";
  for (Index r = 0; r < M.rows(); ++r) {
    std::vector<std::string> cells;
    for (Index c = 0; c < M.cols(); ++c)
      cells.push_back(units.empty() ? num(M(r, c))
                                    : fmt::format("{} {}", num(M(r, c)),
                                                  units[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)]));
    out += fmt::format("| {} | {} |\n", rows[static_cast<std::size_t>(r)], fmt::join(cells, " | "));
  }
  return out;
}

std::vector<std::string> with_units(const std::vector<std::string>& names, const std::vector<std::string>& units) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i < names.size(); ++i)
    out.push_back(units[i].empty() || units[i] == "-" ? names[i] : fmt::format("{} [{}]", names[i], units[i]));
  return out;
}

}  // namespace

PairRequest PairRequest::parse(const std::string& text) {
  const auto colon = text.find(':');
  PairRequest p;
  if (colon != std::string::npos) {
    p.mv = trimmed(text.substr(0, colon));
    p.cv = trimmed(text.substr(colon + 1));
  }
  if (p.mv.empty() || p.cv.empty() || p.cv.find(':') != std::string::npos)
    throw std::invalid_argument(
        fmt::format("--pair '{}': expected MV:CV, an input and a state of the plant", text));
  return p;
}

double PlantAnalysis::rate_scale() const {
  double s = 0.0;
  for (const auto& p : poles) s = std::max(s, std::abs(p));
  return s > 0 ? s : 1.0;
}

PlantAnalysis analyse_plant(const AnalysisRequest& req) {
  OperatingPoint point = OperatingPoint::of_scenario(req.scenario, req.at);
  const std::string at = point.text();
  auto bad = [&](const std::string& what) { return ConfigError(fmt::format("{} (at {})", what, at)); };

  std::vector<std::string> state_names, input_names;
  for (const auto& s : point.states()) state_names.push_back(s.name);
  for (const auto& u : point.inputs()) input_names.push_back(u.name);

  // The pairs' names first: a bad one is the user's, whatever the model says.
  for (std::size_t k = 0; k < req.pairs.size(); ++k) {
    const auto& p = req.pairs[k];
    const std::string flag = fmt::format("--pair {}:{}", p.mv, p.cv);
    if (index_in(input_names, p.mv) == input_names.size())
      throw ConfigError(fmt::format("{}: unknown MV '{}'; plant '{}' has the inputs {}", flag, p.mv, point.plugin(),
                                    fmt::join(input_names, ", ")));
    if (index_in(state_names, p.cv) == state_names.size())
      throw ConfigError(fmt::format("{}: unknown CV '{}'; the CVs are states of plant '{}': {}", flag, p.cv,
                                    point.plugin(), fmt::join(state_names, ", ")));
    for (std::size_t j = 0; j < k; ++j)
      if (req.pairs[j].mv == p.mv && req.pairs[j].cv == p.cv)
        throw ConfigError(fmt::format("{}: the pair is given twice", flag));
    if (!req.cvs.empty() && index_in(req.cvs, p.cv) == req.cvs.size())
      throw ConfigError(fmt::format("{}: CV '{}' is not among the --cv given ({})", flag, p.cv,
                                    fmt::join(req.cvs, ", ")));
  }
  std::vector<std::string> cvs = req.cvs;
  for (std::size_t k = 0; k < cvs.size(); ++k) {
    if (index_in(state_names, cvs[k]) == state_names.size())
      throw ConfigError(fmt::format("--cv {}: unknown CV '{}'; the CVs are states of plant '{}': {}", cvs[k], cvs[k],
                                    point.plugin(), fmt::join(state_names, ", ")));
    if (index_in(cvs, cvs[k]) < k) throw ConfigError(fmt::format("--cv {}: given twice", cvs[k]));
  }
  if (cvs.empty()) {
    for (const auto& s : state_names) {
      const bool paired = std::any_of(req.pairs.begin(), req.pairs.end(), [&](const auto& p) { return p.cv == s; });
      if (paired || req.pairs.empty()) cvs.push_back(s);
    }
  }

  LinearisationOptions opts;
  opts.lags = req.lags;
  opts.outputs = cvs;
  opts.finite_differences = req.finite_differences;

  PlantAnalysis a{req, point, LinearModel{}, {}, {}, false, 0.0, 0.0, {}, {}, "", {}, std::nullopt, "", {}};
  try {
    a.model = linearise(point, opts);
    a.gain = a.model.steady_state_gain();
  } catch (const std::exception& e) {
    throw bad(e.what());
  }
  a.poles = a.model.poles();

  if (point.residual() > kSteadyResidual)
    a.warnings.push_back(fmt::format(
        "the point is not a steady state: {} moves at {:.3g} of its scale per second; the linear model holds "
        "about a moving point (give --at to solve a steady state)",
        point.residual_state(), point.residual()));
  for (const auto& p : a.poles)
    if (right_half_plane(p, a.rate_scale()))
      a.warnings.push_back(fmt::format("pole {} 1/s in the right half-plane: the plant is unstable at this point",
                                       complex_text(p)));

  // Interaction measures of G(0): undefined for a singular one, which is an error.
  const Index rows = a.gain.rows(), cols = a.gain.cols();
  if (gain_rank(a.gain) < std::min(rows, cols))
    throw bad(fmt::format(
        "G(0) = {} (rows {}, columns {}) is singular (rank {} of {}): no RGA, condition number or Niederlinski "
        "index; an MV moves no CV at steady state, or two act alike here; choose another operating point or other "
        "CVs",
        matrix_text(a.gain), fmt::join(a.model.outputs, ", "), fmt::join(a.model.inputs, ", "),
        gain_rank(a.gain), std::min(rows, cols)));
  a.rga = relative_gain_array(a.gain);
  a.rga_pseudo_inverse = rows != cols;
  a.condition_number = condition_number(a.gain);
  a.condition_number_scaled = condition_number(equilibrated(a.gain));

  if (rows == cols) {
    a.zeros = a.model.transmission_zeros();
    for (const auto& z : a.zeros)
      if (right_half_plane(z, a.rate_scale()))
        a.warnings.push_back(fmt::format(
            "transmission zero {} 1/s in the right half-plane: an inverse response in some input direction; it "
            "bounds the closed loops' speed (keep their bandwidth well below {:.3g} 1/s)",
            complex_text(z), std::abs(z)));
  } else {
    a.zeros_note = fmt::format(
        "not computed: the model has {} CVs and {} MVs, and transmission zeros are computed for a square system; "
        "choose the CVs with --cv or --pair",
        rows, cols);
  }

  // The pairs: first-order models on the plant without lags, SIMC on them.
  LinearModel bare;
  if (!req.pairs.empty()) {
    LinearisationOptions bare_opts = opts;
    bare_opts.lags = false;
    bare = linearise(point, bare_opts);
  }
  for (const auto& p : req.pairs) {
    PairAnalysis pa;
    pa.mv = p.mv;
    pa.cv = p.cv;
    pa.mv_index = a.model.input_index(p.mv);
    pa.cv_index = a.model.output_index(p.cv);
    const std::string flag = fmt::format("--pair {}:{}", p.mv, p.cv);
    try {
      pa.step = bare.step_features(pa.mv_index, pa.cv_index);
    } catch (const LinearModelError& e) {
      throw bad(fmt::format("{}: {}", flag, e.what()));
    }
    pa.model = Fopdt{pa.step.gain, pa.step.t63_s, point.lags_s()[pa.mv_index]};
    pa.relative_gain = a.rga(idx(pa.cv_index), idx(pa.mv_index));
    try {
      pa.pi = simc(pa.model, req.rule);
    } catch (const std::invalid_argument& e) {
      throw bad(fmt::format("{}: {}", flag, e.what()));
    }
    if (*pa.relative_gain < 0)
      a.warnings.push_back(fmt::format(
          "{}: the relative gain is {:.3g} < 0: the loop's gain changes sign when the other loops close; pair "
          "otherwise",
          flag, *pa.relative_gain));
    if (pa.step.inverse_response)
      a.warnings.push_back(fmt::format("{}: the step response first moves the wrong way (inverse response)", flag));
    a.pairs.push_back(pa);
  }

  // Niederlinski: for a one-to-one pairing of every CV with every MV.
  if (req.pairs.empty()) {
    a.niederlinski_note = "no pairing given (--pair MV:CV)";
  } else if (rows != cols || static_cast<Index>(a.pairs.size()) != rows) {
    a.niederlinski_note = fmt::format(
        "the pairs are not a one-to-one pairing of the CVs ({}) with the MVs ({}); the index is defined for a "
        "decentralised pairing, not for an MV that serves several CVs through selectors",
        fmt::join(a.model.outputs, ", "), fmt::join(a.model.inputs, ", "));
  } else {
    std::vector<std::size_t> mv_of_cv(static_cast<std::size_t>(rows), static_cast<std::size_t>(cols));
    bool one_to_one = true;
    for (const auto& pa : a.pairs) {
      if (mv_of_cv[pa.cv_index] != static_cast<std::size_t>(cols)) one_to_one = false;
      mv_of_cv[pa.cv_index] = pa.mv_index;
    }
    std::vector<std::size_t> sorted = mv_of_cv;
    std::sort(sorted.begin(), sorted.end());
    if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) one_to_one = false;
    if (!one_to_one) {
      a.niederlinski_note = "the pairs are not one-to-one: some CV or MV appears twice";
    } else {
      a.niederlinski = niederlinski_index(a.gain, mv_of_cv);
      if (*a.niederlinski < 0)
        a.warnings.push_back(fmt::format(
            "the Niederlinski index of the pairing is {:.3g} < 0: with integral action the closed loops are "
            "unstable however they are tuned",
            *a.niederlinski));
    }
  }
  return a;
}

nlohmann::json PlantAnalysis::to_json() const {
  auto named = [](const std::vector<std::string>& names, const std::vector<std::string>& units) {
    nlohmann::json out = nlohmann::json::array();
    for (std::size_t i = 0; i < names.size(); ++i) out.push_back({{"name", names[i]}, {"unit", units[i]}});
    return out;
  };
  auto complex_list = [&](const std::vector<std::complex<double>>& list, bool flag) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& z : list) {
      nlohmann::json e = {{"re", z.real()}, {"im", z.imag()}};
      if (flag) e["rhp"] = right_half_plane(z, rate_scale());
      out.push_back(e);
    }
    return out;
  };
  nlohmann::json units = nlohmann::json::array();
  for (std::size_t r = 0; r < model.outputs.size(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (std::size_t c = 0; c < model.inputs.size(); ++c) row.push_back(per(model.output_units[r], model.input_units[c]));
    units.push_back(row);
  }
  nlohmann::json diagonal = nlohmann::json::array();
  for (Index i = 0; i < std::min(rga.rows(), rga.cols()); ++i) diagonal.push_back(rga(i, i));
  nlohmann::json lags = nlohmann::json::object();
  for (std::size_t i = 0; i < model.inputs.size(); ++i) lags[model.inputs[i]] = point.lags_s()[i];
  nlohmann::json pair_list = nlohmann::json::array();
  for (const auto& p : pairs) {
    const std::string cv_unit = model.output_units[p.cv_index], mv_unit = model.input_units[p.mv_index];
    pair_list.push_back({{"mv", p.mv},
                         {"cv", p.cv},
                         {"Kp", p.model.Kp},
                         {"Kp_unit", per(cv_unit, mv_unit)},
                         {"tau_s", p.model.tau},
                         {"theta_s", p.model.theta},
                         {"relative_gain", p.relative_gain ? nlohmann::json(*p.relative_gain) : nlohmann::json()},
                         {"inverse_response", p.step.inverse_response},
                         {"overshoot", p.step.overshoot},
                         {"simc",
                          {{"rule", request.rule.text()},
                           {"tau_c_s", p.pi.tau_c},
                           {"Kc", p.pi.Kc},
                           {"Kc_unit", per(mv_unit, cv_unit)},
                           {"Ti_s", p.pi.Ti}}}});
  }
  nlohmann::json pairing = nlohmann::json::array();
  if (niederlinski)
    for (const auto& p : pairs) pairing.push_back({{"mv", p.mv}, {"cv", p.cv}});
  nlohmann::json zeros_json = {{"values", complex_list(zeros, true)}};
  if (!zeros_note.empty()) zeros_json["note"] = zeros_note;
  nlohmann::json ni = {{"value", niederlinski ? nlohmann::json(*niederlinski) : nlohmann::json()}};
  if (niederlinski) ni["pairing"] = pairing;
  if (!niederlinski_note.empty()) ni["note"] = niederlinski_note;
  return {{"scenario", point.scenario_name()},
          {"plant", point.plugin()},
          {"operating_point", point.to_json()},
          {"linearisation",
           {{"jacobian", model.jacobian == JacobianSource::analytic ? "analytic" : "finite_differences"},
            {"lags_included", model.with_lags},
            {"lag_s", lags}}},
          {"state_space",
           {{"states", named(model.states, model.state_units)},
            {"inputs", named(model.inputs, model.input_units)},
            {"outputs", named(model.outputs, model.output_units)},
            {"A", matrix_json(model.A)},
            {"B", matrix_json(model.B)},
            {"C", matrix_json(model.C)},
            {"D", matrix_json(model.D)}}},
          {"gain", {{"cvs", model.outputs}, {"mvs", model.inputs}, {"G0", matrix_json(gain)}, {"units", units}}},
          {"rga",
           {{"matrix", matrix_json(rga)},
            {"diagonal", diagonal},
            {"method", rga_pseudo_inverse ? "pseudo-inverse" : "inverse"}}},
          {"condition_number", {{"units", condition_number}, {"scaled", condition_number_scaled}}},
          {"poles", complex_list(poles, true)},
          {"zeros", zeros_json},
          {"pairs", pair_list},
          {"niederlinski", ni},
          {"warnings", warnings}};
}

std::string PlantAnalysis::to_markdown() const {
  const std::string at = "_At: " + point.text() + "._\n\n";
  std::string md = fmt::format("# Linear analysis: scenario {}, plant {}\n\n", point.scenario_name(), point.plugin());

  md += "## Operating point\n\n";
  if (point.solved()) {
    std::vector<std::string> held;
    for (const auto& h : point.held()) held.push_back(fmt::format("{} = {:g}", h.name, h.value));
    md += fmt::format("The steady state with {} held; every other input and disturbance at its t = 0 value.\n\n",
                      fmt::join(held, ", "));
  } else {
    md += "The scenario's initial state (t = 0), as a run starts from it.\n\n";
  }
  auto list = [&](const char* what, const std::vector<PointValue>& values) {
    std::vector<std::string> parts;
    for (const auto& v : values)
      parts.push_back(v.unit.empty() || v.unit == "-" ? fmt::format("{} = {}", v.name, num(v.value))
                                                      : fmt::format("{} = {} {}", v.name, num(v.value), v.unit));
    md += fmt::format("- {}: {}\n", what, parts.empty() ? std::string("none") : fmt::format("{}", fmt::join(parts, ", ")));
  };
  list("states", point.states());
  list("inputs", point.inputs());
  list("disturbances", point.disturbances());
  md += fmt::format("- largest |dx/dt| per state scale: {} 1/s{}\n\n", num(point.residual()),
                    point.residual_state().empty() ? "" : " (" + point.residual_state() + ")");

  md += "## Linear model\n\n" + at;
  md += fmt::format("From {}{}. ", to_string(model.jacobian),
                    model.jacobian == JacobianSource::finite_differences && !request.finite_differences
                        ? " (the plant has no analytic Jacobian)"
                        : "");
  std::vector<std::string> lag_text;
  for (std::size_t i = 0; i < model.inputs.size(); ++i)
    if (point.lags_s()[i] > 0) lag_text.push_back(fmt::format("{} {:g} s", model.inputs[i], point.lags_s()[i]));
  if (lag_text.empty())
    md += "The scenario declares no actuator lags.\n\n";
  else if (model.with_lags)
    md += fmt::format("Actuator lags included as states: {}.\n\n", fmt::join(lag_text, ", "));
  else
    md += fmt::format("Actuator lags left out (--no-lags; the scenario declares {}).\n\n", fmt::join(lag_text, ", "));
  const auto xs = with_units(model.states, model.state_units), us = with_units(model.inputs, model.input_units),
             ys = with_units(model.outputs, model.output_units);
  md += "dx/dt = A x + B u, y = C x + D u, in deviations from the point.\n\n";
  md += "A [1/s]:\n\n" + table("d/dt \\ x", model.states, model.states, model.A) + "\n";
  md += "B:\n\n" + table("d/dt \\ u", model.states, model.inputs, model.B) + "\n";
  md += "C:\n\n" + table("y \\ x", model.outputs, model.states, model.C) + "\n";
  md += "D:\n\n" + table("y \\ u", model.outputs, model.inputs, model.D) + "\n";

  md += "## Steady-state gain G(0) = D - C A^-1 B\n\n" + at;
  std::vector<std::vector<std::string>> units;
  for (std::size_t r = 0; r < model.outputs.size(); ++r) {
    units.emplace_back();
    for (std::size_t c = 0; c < model.inputs.size(); ++c)
      units.back().push_back(per(model.output_units[r], model.input_units[c]));
  }
  md += table("CV \\ MV", ys, us, gain, units) + "\n";

  md += "## Interaction\n\n" + at;
  md += fmt::format("Relative gain array{}:\n\n", rga_pseudo_inverse ? " (of the pseudo-inverse: G is not square)" : "");
  md += table("CV \\ MV", model.outputs, model.inputs, rga) + "\n";
  std::vector<std::string> diag;
  for (Index i = 0; i < std::min(rga.rows(), rga.cols()); ++i)
    diag.push_back(fmt::format("{} <- {}: {}", model.outputs[static_cast<std::size_t>(i)],
                               model.inputs[static_cast<std::size_t>(i)], num(rga(i, i))));
  md += fmt::format("RGA diagonal: {}\n\n", fmt::join(diag, ", "));
  md += fmt::format(
      "Condition number of G(0): {} in the signals' units; {} with each row and column scaled to a largest entry "
      "of 1.\n\n",
      num(condition_number), num(condition_number_scaled));

  md += "## Poles and zeros\n\n" + at;
  auto zlist = [&](const std::vector<std::complex<double>>& list) {
    std::vector<std::string> parts;
    for (const auto& z : list)
      parts.push_back(complex_text(z) + (right_half_plane(z, rate_scale()) ? " (right half-plane)" : ""));
    return parts.empty() ? std::string("none") : fmt::format("{}", fmt::join(parts, ", "));
  };
  md += fmt::format("Poles [1/s]: {}\n\n", zlist(poles));
  if (zeros_note.empty())
    md += fmt::format("Transmission zeros [1/s]: {}\n\n", zlist(zeros));
  else
    md += fmt::format("Transmission zeros: {}\n\n", zeros_note);

  if (!pairs.empty()) {
    md += "## Pairs: first-order models and SIMC settings\n\n" + at;
    md += fmt::format(
        "Kp = G(0) of the pair; tau = when its step response on the plant without actuator lags first reaches 63.2 % "
        "(1 - 1/e) of its final change; theta = the MV's actuator lag (effective delay). SIMC rule: {}.\n\n",
        request.rule.text());
    md += "| MV -> CV | Kp | tau [s] | theta [s] | relative gain | tau_c [s] | Kc | Ti [s] |\n";
    md += "|---|---:|---:|---:|---:|---:|---:|---:|\n";
    for (const auto& p : pairs) {
      const std::string cu = model.output_units[p.cv_index], mu = model.input_units[p.mv_index];
      md += fmt::format("| {} -> {} | {} {} | {} | {} | {} | {} | {} {} | {} |\n", p.mv, p.cv, num(p.model.Kp),
                        per(cu, mu), num(p.model.tau), num(p.model.theta),
                        p.relative_gain ? num(*p.relative_gain) : std::string("-"), num(p.pi.tau_c), num(p.pi.Kc),
                        per(mu, cu), num(p.pi.Ti));
    }
    md += "\n";
    if (niederlinski)
      md += fmt::format("Niederlinski index of the pairing: {}{}\n\n", num(*niederlinski),
                        *niederlinski < 0 ? " (below zero: unstable with integral action)" : "");
    else
      md += fmt::format("Niederlinski index: not defined: {}.\n\n", niederlinski_note);
  }

  if (!warnings.empty()) {
    md += "## Warnings\n\n";
    for (const auto& w : warnings) md += "- " + w + "\n";
    md += "\n";
  }
  while (md.size() > 1 && md[md.size() - 1] == '\n' && md[md.size() - 2] == '\n') md.pop_back();
  return md;
}

void write_analysis(const PlantAnalysis& analysis, const std::filesystem::path& dir, bool force) {
  namespace fs = std::filesystem;
  static const std::vector<std::string> kOwn = {"analysis.json", "analysis.md"};
  std::error_code ec;
  const auto status = fs::symlink_status(dir, ec);
  if (fs::exists(status)) {
    if (!fs::is_directory(status))
      throw ConfigError(fmt::format("{}: exists and is not a directory; choose another --out", dir.string()));
    std::vector<std::string> own, foreign;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string name = e.path().filename().string();
      (index_in(kOwn, name) < kOwn.size() && e.is_regular_file() && !e.is_symlink() ? own : foreign).push_back(name);
    }
    if (ec) throw ConfigError(fmt::format("{}: cannot read: {}", dir.string(), ec.message()));
    std::sort(foreign.begin(), foreign.end());
    if (!own.empty() || !foreign.empty()) {
      if (!force)
        throw ConfigError(fmt::format(
            "{}: exists and is not empty; use --force to replace an earlier analysis there or --out to choose another",
            dir.string()));
      if (!foreign.empty())
        throw ConfigError(fmt::format(
            "{}: holds files design analyse did not write ({}); --force replaces only analysis.json and analysis.md",
            dir.string(), fmt::join(foreign, ", ")));
    }
  } else {
    fs::create_directories(dir, ec);
    if (ec) throw ConfigError(fmt::format("{}: cannot create: {}", dir.string(), ec.message()));
  }
  auto write = [&](const std::string& name, const std::string& text) {
    const fs::path final_path = dir / name, tmp = dir / (name + ".tmp");
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      out << text;
      out.flush();
      if (!out) throw RunError(fmt::format("{}: cannot write", tmp.string()));
    }
    fs::rename(tmp, final_path, ec);
    if (ec) throw RunError(fmt::format("{}: cannot write: {}", final_path.string(), ec.message()));
  };
  write("analysis.json", analysis.to_json().dump(2) + "\n");
  write("analysis.md", analysis.to_markdown() + "\n");
}

}  // namespace arcmas::design
