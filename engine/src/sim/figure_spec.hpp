// The scenario's `figures:` section, checked before the first sample. The
// engine draws nothing (tools/plot/arcmas_plot.py does); it only makes sure
// that every signal a panel names is a column the trajectory will have and
// that every shaded region is a band, so a figure never fails after a run.
#pragma once

#include <functional>
#include <string>

#include <nlohmann/json.hpp>

namespace arcmas {

/** Walk @p document's /figures and call @p column(name, pointer) for each
 *  signal it names (panel signals and signal-valued reference lines); that
 *  callback throws KeyError for a name that is no trajectory column. Throws
 *  KeyError itself for a region whose `above` is not below its `below`. */
void check_figure_spec(const nlohmann::json& document,
                       const std::function<void(const std::string& name, const std::string& pointer)>& column);

}  // namespace arcmas
