// The seeds of `arcmas compare --seeds` (and later a sweep): "1-3", "1,4,7"
// or both, "1-3,7".
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace arcmas {

/** The seeds @p text lists, in the order written, each once. ConfigError
 *  "--seeds 'text': ..." on an empty list, a piece that is not a whole
 *  number or a range, a range that runs backwards, a seed above the
 *  schema's largest integer, or a list of more than 10 000 seeds. */
std::vector<std::uint64_t> parse_seed_list(const std::string& text);

}  // namespace arcmas
