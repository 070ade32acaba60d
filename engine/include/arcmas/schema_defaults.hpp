/**
 * @file schema_defaults.hpp
 * @brief Fill the absent keys of a document from its JSON Schema's "default"s.
 *
 * A default is written once, in the schema. The host fills the run document
 * and every plugin's parameters with it before reading them; a plugin that
 * may be created without the host (its own unit tests) fills its parameters
 * from the schema it embeds, so both read the same values.
 *
 * What is filled:
 *  - for an object, each key of "properties" it lacks whose schema has a
 *    "default" (beside a "$ref" or in the schema the "$ref" names) gets a
 *    copy of it;
 *  - a lacking key whose schema is an object that requires nothing and holds
 *    defaults of its own gets an object with those defaults;
 *  - keys that are present are walked into: through "properties", through
 *    "additionalProperties" for the other keys, and through "items" for the
 *    elements of a list.
 * Same-document "$ref"s are followed. Branches of allOf, anyOf, oneOf and
 * if/then/else are not entered: which of them applies depends on the value.
 * Values of an unexpected type are left alone for the validator to report.
 */
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace arcmas::sdk {

namespace detail {

// Deeper than any real schema; stops a schema that refers to itself from
// creating objects without end.
inline constexpr int kMaxDefaultsDepth = 64;

/** @p schema with its "$ref" chain followed (nullptr if it leads nowhere or
 *  in a circle); only references into the same document are followed. For
 *  nlohmann::json and nlohmann::ordered_json alike. */
template <class Json>
inline const Json* resolve_ref(const Json& root, const Json* schema) {
  for (int hops = 0; schema && schema->is_object() && hops < kMaxDefaultsDepth; ++hops) {
    const auto ref = schema->find("$ref");
    if (ref == schema->end() || !ref->is_string()) return schema;
    const std::string target = ref->template get<std::string>();
    if (target.empty() || target[0] != '#') return nullptr;
    try {
      const typename Json::json_pointer pointer(target.substr(1));
      schema = root.contains(pointer) ? &root.at(pointer) : nullptr;
    } catch (const nlohmann::json::exception&) {
      return nullptr;
    }
  }
  // Still a "$ref" after that many hops: a cycle, which names no schema.
  return schema && schema->is_object() && !schema->contains("$ref") ? schema : nullptr;
}

/** The "default" of a property schema: its own, else its $ref target's. */
inline const nlohmann::json* default_of(const nlohmann::json& root, const nlohmann::json& property) {
  if (!property.is_object()) return nullptr;
  if (const auto d = property.find("default"); d != property.end()) return &*d;
  const nlohmann::json* target = resolve_ref(root, &property);
  if (!target || target == &property) return nullptr;
  const auto d = target->find("default");
  return d != target->end() ? &*d : nullptr;
}

/** Whether a lacking key may be created as an object: creating one that
 *  requires keys would make a valid document invalid. */
inline bool may_create(const nlohmann::json& schema) {
  if (!schema.contains("properties")) return false;
  if (const auto type = schema.find("type"); type != schema.end() && *type != "object") return false;
  const auto required = schema.find("required");
  return required == schema.end() || (required->is_array() && required->empty());
}

inline void fill(nlohmann::json& value, const nlohmann::json& root, const nlohmann::json& schema_in,
                 int depth) {
  if (depth > kMaxDefaultsDepth) return;
  const nlohmann::json* schema = resolve_ref(root, &schema_in);
  if (!schema) return;
  if (value.is_object()) {
    const auto props = schema->find("properties");
    const bool has_props = props != schema->end() && props->is_object();
    if (has_props) {
      for (const auto& [key, property] : props->items()) {
        if (const auto it = value.find(key); it != value.end()) {
          fill(*it, root, property, depth + 1);
        } else if (const nlohmann::json* d = default_of(root, property)) {
          nlohmann::json filled = *d;
          fill(filled, root, property, depth + 1);
          value[key] = std::move(filled);
        } else if (const nlohmann::json* target = resolve_ref(root, &property); target && may_create(*target)) {
          nlohmann::json created = nlohmann::json::object();
          fill(created, root, *target, depth + 1);
          if (!created.empty()) value[key] = std::move(created);
        }
      }
    }
    // Keys that patternProperties may claim are left alone rather than
    // guessed at (matching the patterns would need a regex engine here).
    const auto extra = schema->find("additionalProperties");
    if (extra != schema->end() && extra->is_object() && !schema->contains("patternProperties")) {
      for (auto& [key, child] : value.items()) {
        if (has_props && props->contains(key)) continue;
        fill(child, root, *extra, depth + 1);
      }
    }
  } else if (value.is_array()) {
    const auto items = schema->find("items");
    if (items != schema->end() && items->is_object())
      for (auto& element : value) fill(element, root, *items, depth + 1);
  }
}

}  // namespace detail

/** Fill @p value in place from @p schema (the root of its document, against
 *  which "#/..." references resolve). */
inline void fill_defaults(nlohmann::json& value, const nlohmann::json& schema) {
  detail::fill(value, schema, schema, 0);
}

/** A copy of @p value with the defaults of @p schema filled in. */
inline nlohmann::json with_defaults(nlohmann::json value, const nlohmann::json& schema) {
  fill_defaults(value, schema);
  return value;
}

}  // namespace arcmas::sdk
