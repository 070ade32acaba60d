// A configuration document: YAML turned into JSON, with a map from every
// JSON pointer back to where it was written (file, line, column), so any
// error about a key can say where that key is.
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace arcmas {

/** Where a value was written. For a map entry this is the position of its
 *  key, for a list item the position of the item. */
struct SourceLocation {
  std::string file;  // as given by the user, or "--set key=value" for a command-line override
  int line{0};       // 1-based; 0 when unknown
  int column{0};     // 1-based; 0 when unknown
};

class SourceMap {
 public:
  void set(const std::string& pointer, SourceLocation where);
  /** The location of @p pointer, or of its nearest ancestor that has one. */
  std::optional<SourceLocation> find(const std::string& pointer) const;
  /** Whether @p pointer itself was written in an input (a file or --set),
   *  not filled in later, e.g. from a schema default. */
  bool written(const std::string& pointer) const { return entries_.count(pointer) > 0; }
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

/** The most read_text_file() reads: every input it reads is far smaller. */
constexpr std::size_t kMaxTextFileBytes = std::size_t{64} << 20;

/** The whole content of a file; ConfigError "path: cannot open file" (or
 *  "cannot read file") if it cannot be had, and "path: more than 64 MiB"
 *  past kMaxTextFileBytes. */
std::string read_text_file(const std::filesystem::path& path);

/** @p text as UTF-8 for JSON output: each byte that breaks UTF-8 becomes
 *  U+FFFD. For names the host did not read from YAML, such as an input
 *  file's name on a file system whose names are Latin-1. */
std::string utf8_or_replaced(std::string_view text);

/** Read a YAML file. Plain scalars are typed as in the YAML 1.2 core
 *  schema: true/True/TRUE/false/... are booleans, null/~/nothing is null,
 *  integers (also 0x.., 0o..) are integers and decimals (1e-7, .5, .inf) are
 *  doubles; anything else, and every quoted or block scalar, is a string.
 *  An empty file is an empty map. Throws ConfigError naming file:line:col for
 *  malformed YAML, a duplicate key, a key that is not a scalar, a second
 *  document in the file or an alias cycle; "path: cannot open file" when the
 *  file cannot be read. */
Document load_yaml_file(const std::filesystem::path& path);
/** The same for text already in memory; @p name is used in messages. */
Document load_yaml_text(const std::string& text, const std::string& name);

/** Deep-merge @p overlay into @p base: objects merge key by key, anything
 *  else (arrays included) is replaced by the overlay's value. The source map
 *  follows: replaced subtrees lose their old entries and take the overlay's. */
void merge_into(Document& base, const Document& overlay);

/** Apply "a.b.c=value". A list's item is reached by its index
 *  ("agents.2.params.Kc=1") or, when the items are maps with a "name", by
 *  that name ("agents.tc_5.params.Kc=1"); "*" stands for every item of a
 *  list or every value of a map ("agents.*.params.rate_max=5"), and the
 *  value is set in each place the key reaches (a "*" on an empty list or
 *  map, or a name no item has, is an error listing what there is).
 *  The value is read as a YAML scalar or flow collection, so "n=6000" sets
 *  an integer, "n=\"6000\"" a string and "l=[1,2]" a list. Intermediate
 *  objects are created as needed (also in place of null). The new values are
 *  located at file "--set <assignment>", line 0. Throws ConfigError
 *  ("--set <assignment>: ...") on a missing '=' or empty key, an index past
 *  the end of a list, a path through a scalar or a value that does not
 *  parse; the document is then left unchanged. */
void apply_override(Document& doc, const std::string& assignment);

/** One JSON pointer segment, escaped (RFC 6901: "~" -> "~0", "/" -> "~1"). */
std::string escape_pointer_segment(const std::string& segment);

/** @p parent extended by the key or list index @p segment, escaped. */
std::string child_pointer(const std::string& parent, const std::string& segment);

/** The unescaped segments of @p pointer ("" has none). A malformed pointer
 *  (a stray "~", no leading "/") is split at each "/" as written, so that a
 *  message about it can still be shown. */
std::vector<std::string> pointer_segments(const std::string& pointer);

/** "/agents/3/plugin" -> "agents[3].plugin"; "" -> "(document)". */
std::string pointer_to_key(const std::string& pointer);

/** "file:line:col: key: message" (or "file: key: message" when the line is
 *  unknown, "key: message" when nothing is known) for a problem at
 *  @p pointer; a pointer without an entry, such as a missing key, is placed
 *  at its nearest ancestor's location. */
std::string locate(const SourceMap& map, const std::string& pointer, const std::string& message);

/** @p path as the YAML file that wrote the value at @p pointer means it: a
 *  relative path is relative to that file's folder; one given by --set, or
 *  at a key of no known file, is relative to the current directory. */
std::filesystem::path resolve_relative(const Document& doc, const std::string& pointer, const std::string& path);

/** Validate @p doc.json (or the value at @p pointer inside it) against a JSON
 *  Schema (draft 7, as valijson supports it); on failure throw ConfigError
 *  for the most specific problem (the deepest path, then the earliest in the
 *  file), located with the source map. Messages read, for example:
 *    unknown key 'x'; expected one of a, b      (at the key itself)
 *    missing required key 'x'                   (at the enclosing map)
 *    expected number, got "abc"
 *    'pii' is not one of pi, rule, llm
 *    -1 is less than the minimum 0
 *  A failed anyOf/oneOf is described by the owning schema's "description"
 *  or by its branches; a failed "pattern" by the description of the schema
 *  that holds it. */
void validate_against(const Document& doc, const nlohmann::json& schema,
                      const std::string& pointer = "");

/** Load a JSON Schema file; ConfigError "path: schema does not parse: ..."
 *  if it does not parse, "path: cannot open file" if it cannot be read. */
nlohmann::json load_schema_file(const std::filesystem::path& path);

}  // namespace arcmas
