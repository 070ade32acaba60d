// A plugin's parameters as rows of a table, read from its JSON Schema: what
// `arcmas describe` prints and docs/plugins.md is made of.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace arcmas {

/** One parameter. Nested keys are flattened into the path: "a.b" for a key
 *  of an object, "a[]" for the elements of a list, "a.<key>" for the values
 *  of a map whose keys the user chooses. */
struct ParamRow {
  std::string path;
  std::string type;           ///< "number", "string|number", "duration", ... ("" if unstated)
  std::string unit;           ///< the schema's "x-unit" ("" if none)
  std::string default_value;  ///< the "default" as JSON text, strings bare ("" if none)
  std::string bounds;         ///< e.g. ">= 0, <= 100", "one of: a, b", "2 items"
  std::string description;
  bool required{false};
};

/** The rows of @p schema, in the order its "properties" list them (so parse
 *  it as an ordered_json), each object's keys after the key that holds it. Same-document "$ref"s are followed, with the keys beside a
 *  "$ref" taking precedence; the alternatives of a oneOf/anyOf that have
 *  properties of their own are each flattened under the same path. */
std::vector<ParamRow> param_rows(const nlohmann::ordered_json& schema);

}  // namespace arcmas
