// Reading and writing the small files a compare or sweep directory holds.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace arcmas {

/** The JSON in @p p, or null if it cannot be read or does not parse. */
nlohmann::json read_json_or_null(const std::filesystem::path& p);

/** Write @p text to @p p (replacing it); RunError if that fails. */
void write_text(const std::filesystem::path& p, const std::string& text);

/** Write @p text to a temporary file beside @p p, then rename it over @p p,
 *  so that a reader (another shard) never sees half of it. */
void write_text_atomically(const std::filesystem::path& p, const std::string& text);

}  // namespace arcmas
