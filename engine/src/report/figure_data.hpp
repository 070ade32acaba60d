// Run directories reduced to what their figures show: figure_data.json. Each
// trajectory is read once; every series a figure draws is reduced to the
// minimum, maximum and last value in each of a fixed number of equal time
// buckets (one per pixel column), runs of the same label are the seeds of
// one group and get a seed median with a min-max band, and the mode, winner
// and regime rasters become run-length spans. The static figures
// (tools/plot/arcmas_plot.py) and the interactive report are both drawn
// from that file; neither reads a trajectory. docs/outputs.md describes it.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace arcmas {

/** min, max and last value of one series in each of `columns` equal time
 *  buckets over [t_from, t_to]; a bucket no sample fell in holds none. */
class ColumnReduction {
 public:
  ColumnReduction(double t_from, double t_to, std::size_t columns);

  /** Add the sample (t, y); t outside [t_from, t_to] and y not finite are
   *  ignored. Samples come in time order (the last one of a bucket wins). */
  void add(double t, double y);
  /** The bucket @p t falls in, or nullopt outside the window. */
  std::optional<std::size_t> bucket(double t) const;
  /** The centre time of bucket @p i. */
  double centre(std::size_t i) const;

  std::size_t columns() const { return last_.size(); }
  const std::vector<std::optional<double>>& min() const { return min_; }
  const std::vector<std::optional<double>>& max() const { return max_; }
  const std::vector<std::optional<double>>& last() const { return last_; }

 private:
  double t_from_, t_to_;
  std::vector<std::optional<double>> min_, max_, last_;
};

/** A piecewise-constant series (each value holds from its time until the
 *  next; the last until @p t_end) reduced as ColumnReduction does: each
 *  bucket's min and max over the values that hold in it, its last value
 *  the one that holds at its end. What a supervisor's parameters need. */
ColumnReduction reduce_steps(const std::vector<double>& times, const std::vector<double>& values, double t_from,
                             double t_to, std::size_t columns, double t_end);

/** One run-length span of a raster: state `state` from t0 to t1. */
struct Span {
  double t0{0}, t1{0};
  std::size_t state{0};
  bool operator==(const Span&) const = default;
};

/** The spans of a piecewise-constant state sequence: each state holds from
 *  its time until the next (the last until @p t_end); neighbours of the
 *  same state merge; spans are clipped to [t_from, t_to] and empty ones
 *  dropped. */
std::vector<Span> spans_of(const std::vector<double>& times, const std::vector<std::size_t>& states, double t_end,
                           double t_from, double t_to);

/** @p spans at the resolution of @p columns equal buckets of [t_from,
 *  t_to]: each bucket takes the state that holds longest in it (the lower
 *  index on a tie), neighbours of one state merge. For a raster whose
 *  state changes more often than a column can show. */
std::vector<Span> spans_at_columns(const std::vector<Span>& spans, double t_from, double t_to, std::size_t columns);

/** The seed envelope of several runs' reductions of one series: per
 *  bucket the median over the seeds of their last values, the minimum of
 *  their minima and the maximum of their maxima, over the seeds that have
 *  the bucket. */
struct SeedEnvelope {
  std::vector<std::optional<double>> median, lo, hi;
};
SeedEnvelope seed_envelope(const std::vector<const ColumnReduction*>& seeds);

struct FigureDataRequest {
  std::vector<std::filesystem::path> runs;  // run directories
  std::vector<std::string> labels;          // one per run (runs sharing one are seeds of a group), or none
  std::vector<std::string> signals;         // one panel each instead of the scenario's overlay, or none
  std::optional<double> from_s, to_s;       // the window [s], or the whole run
  std::size_t columns{1200};                // buckets (pixel columns) of the reduction
  unsigned threads{0};                      // readers at a time; 0: one per core (the output does not depend on it)
  std::filesystem::path relative_to;        // run directories are named relative to this folder, if given
};

/** The contents of figure_data.json for @p request. ConfigError for bad
 *  input: a damaged or unreadable output file, a --signals name that is no
 *  trajectory column; the first in the order of the runs. A killed run's
 *  files are read up to their last whole line (and a warning says so). */
nlohmann::json figure_data(const FigureDataRequest& request);

/** What a live view needs to draw one run's figures as figure_data() does,
 *  from the run's manifest and trajectory header alone, before or while the
 *  run writes its rows: the window (t_from_h, t_to_h over `columns`
 *  buckets), the group (the architecture) and seed, the overlay's panels
 *  (the scenario's `figures:`, or by the signals' roles: each panel's
 *  `signals`, `references` (reference lines), `limits`, `regions`, and
 *  `moving_only`, the disturbances drawn only once they move), the agents
 *  whose agents/<name>.jsonl feed the mode raster (in config order), the
 *  MVs of the winner raster, and the colours: `mode_colours`, `palette`,
 *  `none` and `none_colour`. ConfigError when the run has no manifest or
 *  no trajectory header yet. docs/running.md describes its use. */
nlohmann::json figure_layout(const std::filesystem::path& run_dir, std::size_t columns = 1200);

/** @p data as figure_data.json's text: compact, numbers at 7 significant
 *  digits, the same bytes for the same data. */
std::string figure_data_text(const nlohmann::json& data);

}  // namespace arcmas
