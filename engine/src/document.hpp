// A configuration document: YAML turned into JSON, with a map from every
// JSON pointer back to where it was written (file, line, column), so any
// error about a key can say where that key is.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace arcmas {

struct SourceLocation {
  std::string file;  // as given by the user, or "--set" for a command-line override
  int line{0};       // 1-based; 0 when unknown
  int column{0};     // 1-based; 0 when unknown
};

class SourceMap {
 public:
  void set(const std::string& pointer, SourceLocation where);
  /** The location of @p pointer, or of its nearest ancestor that has one. */
  std::optional<SourceLocation> find(const std::string& pointer) const;
  /** Copy every entry of @p other (overwriting), e.g. after a merge. */
  void merge(const SourceMap& other);
  /** Drop every entry at or below @p pointer (before replacing that value). */
  void erase_below(const std::string& pointer);

 private:
  std::map<std::string, SourceLocation> entries_;
};

struct Document {
  nlohmann::json json = nlohmann::json::object();
  SourceMap map;
};

/** Read a YAML file. Plain scalars become numbers, booleans or null where
 *  they read as such; quoted scalars stay strings. Malformed YAML or a
 *  duplicate key throws ConfigError naming file:line:col. */
Document load_yaml_file(const std::filesystem::path& path);
/** The same for text already in memory; @p name is used in messages. */
Document load_yaml_text(const std::string& text, const std::string& name);

/** Deep-merge @p overlay into @p base: objects merge key by key, anything
 *  else (arrays included) is replaced by the overlay's value. */
void merge_into(Document& base, const Document& overlay);

/** Apply "a.b.c=value" (list elements by index: "agents.2.params.Kc=1").
 *  The value is read as a YAML scalar or flow collection. Intermediate
 *  objects are created as needed. Throws ConfigError on a malformed
 *  assignment or an index past the end of a list. */
void apply_override(Document& doc, const std::string& assignment);

/** "/agents/3/plugin" -> "agents[3].plugin" */
std::string pointer_to_key(const std::string& pointer);

/** "file:line:col: key: message" (or "file: key: message" when the line is
 *  unknown) for a problem at @p pointer. */
std::string locate(const SourceMap& map, const std::string& pointer, const std::string& message);

/** Validate @p doc.json (or the value at @p pointer inside it) against a JSON
 *  Schema (draft 7, as valijson supports it); on failure throw ConfigError
 *  for the first, most specific problem, located with the source map. An
 *  unexpected key is reported as "unknown key 'x'; expected one of a, b". */
void validate_against(const Document& doc, const nlohmann::json& schema,
                      const std::string& pointer = "");

/** Load a JSON Schema file; ConfigError if it does not parse. */
nlohmann::json load_schema_file(const std::filesystem::path& path);

}  // namespace arcmas
