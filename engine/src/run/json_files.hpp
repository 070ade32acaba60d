// Reading and writing the small files a compare or sweep directory holds.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace arcmas {

/** The JSON in @p p, or null if it cannot be read or does not parse. */
nlohmann::json read_json_or_null(const std::filesystem::path& p);

/** The JSON object in @p file, a file arcmas wrote and reads back (a
 *  manifest, a campaign plan), parsed within the project's JSON bounds and
 *  checked against schemas/@p schema_name before anything uses it: a
 *  hand-edited member of another type is a ConfigError "FILE: KEY: message"
 *  naming the member (its JSON pointer written as a key, e.g.
 *  "plugins[0].sha256"), a syntax error "FILE:LINE:COL: not JSON: ...". */
nlohmann::json read_checked_json(const std::filesystem::path& file, const std::string& schema_name);

/** read_checked_json() of a run's manifest (schemas/manifest.schema.json). */
nlohmann::json read_manifest(const std::filesystem::path& file);
/** read_manifest(), or null when @p file does not exist (a run not started). */
nlohmann::json read_manifest_if_any(const std::filesystem::path& file);
/** read_checked_json() of a sweep's campaign.json
 *  (schemas/campaign_plan.schema.json). */
nlohmann::json read_campaign_plan(const std::filesystem::path& file);

/** The member @p key of the object @p j, read back from a file arcmas wrote
 *  (a manifest, a campaign plan) that may have been edited by hand: nullptr
 *  when there is no such member (or it is null), else the member, which
 *  @p is (e.g. &nlohmann::json::is_string) must accept. Otherwise a
 *  ConfigError "FILE: KEY: expected EXPECTED, got VALUE", where the
 *  library's own type_error would name neither the file nor the key.
 *  @p pointer is where @p j sits in the file ("" for the top). */
const nlohmann::json* checked_member(const nlohmann::json& j, const std::string& pointer, const std::string& key,
                                     bool (nlohmann::json::*is)() const noexcept, const char* expected,
                                     const std::filesystem::path& file);

/** checked_member() of a string: its text, or @p fallback when absent. */
std::string string_member(const nlohmann::json& j, const std::string& pointer, const std::string& key,
                          const std::filesystem::path& file, const std::string& fallback = "");

/** Write @p text to @p p (replacing it); RunError if that fails. */
void write_text(const std::filesystem::path& p, const std::string& text);

/** Write @p text to a temporary file beside @p p, then rename it over @p p,
 *  so that a reader (another shard) never sees half of it. */
void write_text_atomically(const std::filesystem::path& p, const std::string& text);

}  // namespace arcmas
