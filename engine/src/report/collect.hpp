// `arcmas collect DIR`: a sweep directory's runs merged into runs.csv (one
// row per planned run), and summary.csv and summary.md: per group of runs
// (by default one per scenario, architecture and grid point) the n, mean,
// sd, min, median, max and 95 % CI of the mean of every metric, over the
// completed runs only (the others are listed, not averaged), and
// report.html with a box plot per metric. A grouping given by `by` writes
// the same four files under names of its own (runs-by-KEYS.csv,
// summary-by-KEYS.csv and .md, report-by-KEYS.html), so that it never
// overwrites the default's files, nor they its.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace arcmas {

struct CollectRequest {
  std::filesystem::path dir;
  /** Group by these keys (scenario, architecture, seed or grid axes); empty:
   *  scenario, architecture and every grid axis, written to the plain file
   *  names; given: to names tagged "-by-" and the keys joined by '-', each
   *  byte other than an ASCII letter, digit or '_' written as '_'. */
  std::vector<std::string> by;
};

struct CollectOutcome {
  std::size_t runs{0};
  std::size_t complete{0};
  std::size_t groups{0};
  std::vector<std::filesystem::path> written;
};

/** ConfigError when DIR holds no readable campaign.json or --by names an
 *  unknown key; RunError when a file cannot be written. */
CollectOutcome collect(const CollectRequest& request);

}  // namespace arcmas
