#include "monolith_answer.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <fmt/format.h>

#include "arcmas/toolkit/llm_failure.hpp"

namespace arcmas::plugins::emulated {

namespace {

double number(const nlohmann::json& o, const char* key) {
  if (!o.is_object() || !o.contains(key) || !o.at(key).is_number())
    throw std::runtime_error(std::string("no number '") + key + "' in " + o.dump());
  const double v = o.at(key).get<double>();
  if (!std::isfinite(v)) throw std::runtime_error(std::string("'") + key + "' is not finite");
  return v;
}

}  // namespace

bool is_monolith_request(const nlohmann::json& request) {
  return request.is_object() && request.contains("context") && request.at("context").is_object() &&
         request.at("context").value("kind", std::string{}) == "monolith";
}

std::optional<std::string> monolith_answer(const nlohmann::json& request, std::string& error) {
  const auto& c = request.at("context");
  try {
    if (!c.contains("cvs") || !c.at("cvs").is_object() || !c.contains("constraints") ||
        !c.at("constraints").is_array() || !c.contains("mvs") || !c.at("mvs").is_array())
      throw std::runtime_error("it lacks cvs, constraints or mvs");
    const auto& mvs = c.at("mvs");
    std::vector<double> sum_w(mvs.size(), 0.0), sum_wt(mvs.size(), 0.0);
    std::string top;  // the constraint with the largest weight, for the rationale
    double top_w = 0;
    for (const auto& k : c.at("constraints")) {
      const std::string cv = k.at("cv").get<std::string>();
      const double y = number(c.at("cvs"), cv.c_str());
      const double bound = number(k, "bound"), band = number(k, "band"), rank = number(k, "rank");
      if (!(band > 0) || !(rank >= 1)) throw std::runtime_error("a band or rank is not positive");
      const double past = k.at("side").get<std::string>() == "upper" ? y - bound : bound - y;
      const double d = std::clamp((past + band) / (2 * band), 0.0, 1.0);
      if (d <= 0) continue;
      const double w = d / rank;
      if (w > top_w) {
        top_w = w;
        top = k.at("name").get<std::string>();
      }
      for (const auto& [mv, dir] : k.at("mvs").items())
        for (std::size_t m = 0; m < mvs.size(); ++m) {
          if (mvs[m].at("name").get<std::string>() != mv) continue;
          const double def = number(mvs[m], "default");
          const double end = dir.get<std::string>() == "raise" ? number(mvs[m], "hi") : number(mvs[m], "lo");
          sum_w[m] += w;
          sum_wt[m] += w * (def + d * (end - def));
        }
    }
    nlohmann::ordered_json a;
    for (std::size_t m = 0; m < mvs.size(); ++m) {
      const double lo = number(mvs[m], "lo"), hi = number(mvs[m], "hi");
      if (!(lo < hi)) throw std::runtime_error("an MV's range is empty");
      const double u = sum_w[m] > 0 ? sum_wt[m] / sum_w[m] : number(mvs[m], "default");
      a[mvs[m].at("name").get<std::string>()] =
          static_cast<int>(std::clamp(std::lround(100.0 * (u - lo) / (hi - lo)), 0L, 100L));
    }
    const auto max = c.value("rationale_max", static_cast<std::int64_t>(240));
    const std::string why = top.empty() ? "nothing presses; every actuator at its default."
                                        : "a weighted compromise of the pressing limits, led by " + top + ".";
    a["rationale"] = sdk::llm::first_chars("[emulated] " + why, static_cast<std::size_t>(std::max<std::int64_t>(max, 0)));
    return a.dump();
  } catch (const std::exception& e) {
    error = std::string("the monolith request's context is unusable: ") + e.what();
    return std::nullopt;
  }
}

}  // namespace arcmas::plugins::emulated
