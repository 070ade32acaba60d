#include "sim/figure_spec.hpp"

#include <fmt/format.h>

#include "base/errors.hpp"

namespace arcmas {

void check_figure_spec(const nlohmann::json& document,
                       const std::function<void(const std::string& name, const std::string& pointer)>& column) {
  const auto* panels = [&]() -> const nlohmann::json* {
    const auto figures = document.find("figures");
    if (figures == document.end() || !figures->is_object()) return nullptr;
    const auto overlay = figures->find("overlay");
    if (overlay == figures->end() || !overlay->is_object() || !overlay->contains("panels")) return nullptr;
    return &overlay->at("panels");
  }();
  if (!panels) return;
  // The schema has checked the shapes; only names and bands are left.
  for (std::size_t p = 0; p < panels->size(); ++p) {
    const auto& panel = (*panels)[p];
    const std::string at = fmt::format("/figures/overlay/panels/{}", p);
    const auto& signals = panel.at("signals");
    for (std::size_t s = 0; s < signals.size(); ++s)
      column(signals[s].get<std::string>(), fmt::format("{}/signals/{}", at, s));
    if (const auto lines = panel.find("lines"); lines != panel.end())
      for (std::size_t l = 0; l < lines->size(); ++l)
        if (const auto signal = (*lines)[l].find("signal"); signal != (*lines)[l].end())
          column(signal->get<std::string>(), fmt::format("{}/lines/{}/signal", at, l));
    if (const auto regions = panel.find("regions"); regions != panel.end())
      for (std::size_t r = 0; r < regions->size(); ++r) {
        const auto& region = (*regions)[r];
        if (region.contains("above") && region.contains("below") &&
            !(region.at("above").get<double>() < region.at("below").get<double>()))
          throw KeyError(fmt::format("{}/regions/{}", at, r),
                         fmt::format("the band is empty: above ({}) must be less than below ({})",
                                     region.at("above").get<double>(), region.at("below").get<double>()));
      }
  }
}

}  // namespace arcmas
