// What a run writes: the `outputs` key of the run document.
#pragma once

#include <string>

#include "codec/compression.hpp"

namespace arcmas {

/** What a run writes (the `outputs` key). */
struct OutputConfig {
  /** full: the trajectory every record_period and every event log;
   *  decimated: the same with record_period longer than the sample period;
   *  metrics: neither (the manifest, metrics.json and any LLM cassette). */
  enum class Level { full,
                     decimated,
                     metrics };
  Level level{Level::full};
  Compression compression{Compression::none};
  int compression_level{0};    // 0: the codec's default (kDefaultCompressionLevel)
  int significant_digits{0};   // > 0: trajectory numbers but t rounded to this many (lossy)
  bool dedup_cassette{false};  // cassette: deduplicated
  bool keep_cassette{true};    // cassette: none (level metrics only) clears it
};

/** @p name ("trajectory.csv") as this run writes it: with the suffix of
 *  its compression. */
inline std::string output_file_name(const OutputConfig& o, const std::string& name) {
  return name + compression_suffix(o.compression);
}

}  // namespace arcmas
