// JSON read from a file the project wrote earlier (a manifest, metrics,
// a campaign's plan), within the SDK's bounds on depth, size and value
// count (arcmas/toolkit/bounded_json.hpp), with a located error.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace arcmas {

/** "line:col" (both from 1) of byte @p offset (from 0) of @p text. */
std::string json_line_col(const std::string& text, std::size_t offset);

/** @p text, read from @p name, as one JSON value.
 *  @throws ConfigError "NAME:LINE:COL: not JSON: ..." for malformed JSON or
 *          a text past a bound (nested deeper than 512 levels, ...);
 *          "NAME: not JSON: ..." for a number too large for a double. */
nlohmann::json parse_json_input(const std::string& text, const std::string& name);

/** @p file read (read_text_file()) and parsed by parse_json_input(). */
nlohmann::json read_json_input(const std::filesystem::path& file);

}  // namespace arcmas
