// Flattening a plugin's parameter schema into table rows.
//
// Units are not part of JSON Schema; the shipped schemas state them with the
// keyword "x-unit" (validators ignore keywords they do not know), and that is
// the only place this reads a unit from.
#include "plugin/param_rows.hpp"

#include "arcmas/schema_defaults.hpp"

#include <algorithm>
#include <set>

namespace arcmas {

namespace {

using json = nlohmann::ordered_json;

constexpr int kMaxDepth = 32;

using arcmas::sdk::detail::resolve_ref;

/** A number as JSON writes it. */
std::string number_text(const json& v) { return v.dump(); }

/** The keys beside a "$ref" merged over its target's (the beside ones win). */
json merged(const json& root, const json& node) {
  if (!node.is_object() || !node.contains("$ref")) return node;
  const json* target = resolve_ref(root, &node);
  json out = target ? *target : json::object();
  for (const auto& [key, value] : node.items())
    if (key != "$ref") out[key] = value;
  return out;
}

/** The name of the definition a "$ref" names, when it is a plain value type
 *  (no properties of its own): "duration" reads better than its oneOf. */
std::string ref_type_name(const json& root, const json& node) {
  const auto ref = node.find("$ref");
  if (ref == node.end() || !ref->is_string()) return {};
  const json* target = resolve_ref(root, &node);
  if (!target || target->contains("properties") || target->contains("items") ||
      target->value("type", json()) == "object" || target->value("type", json()) == "array")
    return {};
  // Alternatives that are objects or lists make a structure, not a value type.
  for (const char* key : {"oneOf", "anyOf"})
    if (const auto alts = target->find(key); alts != target->end() && alts->is_array())
      for (const auto& alt : *alts)
        if (alt.is_object() && (alt.contains("properties") || alt.value("type", json()) == "object" ||
                                alt.value("type", json()) == "array"))
          return {};
  const std::string s = ref->get<std::string>();
  return s.substr(s.rfind('/') + 1);
}

/** "a|b" from a "type" (string or list), else from the alternatives' types. */
std::string type_text(const json& root, const json& node, int depth) {
  if (depth > kMaxDepth) return {};
  if (const auto t = node.find("type"); t != node.end()) {
    if (*t == "array") {
      // A list of plain values reads as "number[]".
      if (const auto items = node.find("items"); items != node.end() && items->is_object()) {
        const json item = merged(root, *items);
        const std::string named = ref_type_name(root, *items);
        const std::string inner = named.empty() ? type_text(root, item, depth + 1) : named;
        if (!inner.empty() && inner != "object" && inner.find('|') == std::string::npos) return inner + "[]";
      }
    }
    if (t->is_string()) return t->get<std::string>();
    std::string out;
    if (t->is_array())
      for (const auto& e : *t) out += (out.empty() ? "" : "|") + e.get<std::string>();
    return out;
  }
  if (node.contains("enum")) {
    std::set<std::string> kinds;
    for (const auto& e : node["enum"]) kinds.insert(e.type_name());
    std::string out;
    for (const auto& k : kinds) out += (out.empty() ? "" : "|") + k;
    return out;
  }
  for (const char* key : {"oneOf", "anyOf"}) {
    const auto alts = node.find(key);
    if (alts == node.end() || !alts->is_array()) continue;
    std::vector<std::string> parts;
    for (const auto& alt : *alts) {
      const json m = merged(root, alt);
      const std::string named = ref_type_name(root, alt);
      const std::string t = named.empty() ? type_text(root, m, depth + 1) : named;
      if (!t.empty() && std::find(parts.begin(), parts.end(), t) == parts.end()) parts.push_back(t);
    }
    std::string out;
    for (const auto& p : parts) out += (out.empty() ? "" : "|") + p;
    return out;
  }
  return {};
}

/** A default as it would be written in YAML: strings bare, unless empty. */
std::string value_text(const json& v) {
  return v.is_string() && !v.get<std::string>().empty() ? v.get<std::string>() : v.dump();
}

std::string bounds_text(const json& node) {
  std::vector<std::string> parts;
  const auto add = [&](const char* key, const char* op) {
    if (const auto v = node.find(key); v != node.end() && v->is_number())
      parts.push_back(std::string(op) + " " + number_text(*v));
  };
  add("minimum", ">=");
  add("exclusiveMinimum", ">");
  add("maximum", "<=");
  add("exclusiveMaximum", "<");
  if (const auto e = node.find("enum"); e != node.end() && e->is_array()) {
    std::string list;
    for (const auto& v : *e) list += (list.empty() ? "" : ", ") + value_text(v);
    parts.push_back("one of: " + list);
  }
  const auto lo = node.find("minItems"), hi = node.find("maxItems");
  if (lo != node.end() && hi != node.end() && *lo == *hi)
    parts.push_back(number_text(*lo) + " items");
  else {
    if (lo != node.end()) parts.push_back(">= " + number_text(*lo) + " items");
    if (hi != node.end()) parts.push_back("<= " + number_text(*hi) + " items");
  }
  if (const auto v = node.find("minLength"); v != node.end() && *v != 0)
    parts.push_back(">= " + number_text(*v) + " characters");
  if (const auto v = node.find("minProperties"); v != node.end() && *v != 0)
    parts.push_back(">= " + number_text(*v) + " keys");
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : ", ") + p;
  return out;
}

class Flattener {
 public:
  explicit Flattener(const json& root) : root_(root) {}

  /** @p required_here: whether this object's "required" marks its keys (not
   *  so for the alternatives of a oneOf, where it tells them apart). */
  void object_keys(const json& node, const std::string& prefix, int depth, bool required_here = true) {
    if (depth > kMaxDepth) return;
    const json schema = merged(root_, node);
    std::set<std::string> required;
    if (const auto r = schema.find("required"); required_here && r != schema.end() && r->is_array())
      for (const auto& k : *r)
        if (k.is_string()) required.insert(k.get<std::string>());
    if (const auto props = schema.find("properties"); props != schema.end() && props->is_object())
      for (const auto& [key, sub] : props->items())
        row(sub, prefix.empty() ? key : prefix + "." + key, required.count(key) > 0, depth + 1);
    if (const auto extra = schema.find("additionalProperties"); extra != schema.end() && extra->is_object())
      row(*extra, (prefix.empty() ? "" : prefix + ".") + "<key>", false, depth + 1);
    for (const char* key : {"oneOf", "anyOf", "allOf"})
      if (const auto alts = schema.find(key); alts != schema.end() && alts->is_array())
        for (const auto& alt : *alts) object_keys(alt, prefix, depth + 1, std::string(key) == "allOf");
  }

  std::vector<ParamRow> rows;

 private:
  void row(const json& node, const std::string& path, bool required, int depth) {
    if (depth > kMaxDepth) return;
    const json schema = merged(root_, node);
    ParamRow r;
    r.path = path;
    r.required = required;
    r.type = ref_type_name(root_, node);
    if (r.type.empty()) r.type = type_text(root_, schema, 0);
    r.unit = schema.value("x-unit", "");
    if (const auto d = schema.find("default"); d != schema.end()) r.default_value = value_text(*d);
    r.bounds = bounds_text(schema);
    r.description = schema.value("description", "");
    rows.push_back(std::move(r));
    descend(schema, path, depth);
  }

  /** What lies below a key: its object's keys, its list's elements. */
  void descend(const json& schema, const std::string& path, int depth) {
    object_keys(schema, path, depth + 1);
    if (const auto items = schema.find("items"); items != schema.end() && items->is_object()) {
      const json item = merged(root_, *items);
      if (has_keys(item)) {
        if (item.contains("description")) {
          ParamRow r;
          r.path = path + "[]";
          r.type = "object";
          r.description = item.value("description", "");
          rows.push_back(std::move(r));
        }
        object_keys(item, path + "[]", depth + 1);
      } else if (const auto inner = item.find("items"); inner != item.end())
        row(item, path + "[]", false, depth + 1);
    }
  }

  bool has_keys(const json& schema, int depth = 0) const {
    if (depth > kMaxDepth || !schema.is_object()) return false;
    if (schema.contains("properties") || schema.value("additionalProperties", json(false)).is_object())
      return true;
    for (const char* key : {"oneOf", "anyOf", "allOf"})
      if (const auto alts = schema.find(key); alts != schema.end() && alts->is_array())
        for (const auto& alt : *alts)
          if (has_keys(merged(root_, alt), depth + 1)) return true;
    return false;
  }

  const json& root_;
};

}  // namespace

std::vector<ParamRow> param_rows(const nlohmann::ordered_json& schema) {
  Flattener f(schema);
  f.object_keys(schema, "", 0);
  return std::move(f.rows);
}

}  // namespace arcmas
