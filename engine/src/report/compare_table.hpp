// The table `arcmas compare` writes: one row per architecture, one column
// per reported metric, each cell the median and range over the seeds that
// completed. Built once, then written as Markdown (for people), CSV (for
// programs: every digit, median, min and max apart) and as the HTML
// report's table.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "config/run_config.hpp"
#include "output/csv_field.hpp"

namespace arcmas {

/** The median, min and max of a non-empty set of values. */
struct Summary {
  double median{0};
  double min{0};
  double max{0};
};
Summary summarize(std::vector<double> values);

struct TableRow {
  std::string architecture;                   // the architecture's name
  std::string file;                           // its file name
  std::string backends;                       // which LLM backends and models answer which role, stand-ins marked
  bool stand_in{false};                       // some role is answered by a stand-in
  std::vector<std::string> stand_in_plugins;  // the stand-ins that answer, such as emulated
  std::size_t completed{0};                   // seeds whose run completed
  /** Per column, one value per completed seed (in seed order). */
  std::vector<std::vector<double>> values;
  /** "seed N: reason", one per failed run. */
  std::vector<std::string> failures;
};

struct CompareTable {
  std::string scenario;
  std::vector<std::uint64_t> seeds;
  std::vector<ReportColumn> columns;
  std::vector<TableRow> rows;
};

/** The caption: scenario, seed count and what a cell holds. */
std::string table_caption(const CompareTable& t);
/** Header and rows as people read them (Markdown and HTML): a cell is the
 *  value in its column's format, or "median [min–max]" with several seeds,
 *  or "failed". */
std::vector<std::vector<std::string>> display_cells(const CompareTable& t);
std::string table_markdown(const CompareTable& t);
std::string table_csv(const CompareTable& t);

/** @p s as one Markdown table cell (| escaped, no line breaks). */
std::string md_cell(const std::string& s);

/** @p v in a column's format (".2f", ".4g", ...). */
std::string format_value(double v, const std::string& format);

}  // namespace arcmas
