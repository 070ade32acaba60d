// A box plot as inline SVG, for collect's report.html: one box per group
// (quartiles, median, whiskers to the extremes, every value as a dot), on
// a shared linear axis. Text only, so the page stays self-contained.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace arcmas {

struct BoxGroup {
  std::string label;
  std::vector<double> values;  // may be empty: the group is named, with no box
};

/** The SVG element (width 640 px, a row of 26 px per group). */
std::string box_plot_svg(const std::string& title, const std::vector<BoxGroup>& groups);

}  // namespace arcmas
