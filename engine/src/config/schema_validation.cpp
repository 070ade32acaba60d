// JSON Schema validation of configuration documents, with error messages
// that name the key, where it was written, and what was expected.
//
// valijson reports every failure with a context path and a fixed English
// description. We convert the paths to JSON pointers, pick the most specific
// failure (the deepest path; the earliest in the file on a tie), and rewrite
// the common kinds of failure using the parts of the schema that apply at
// that path, so a message can list the allowed keys, types or values.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <system_error>
#include <tuple>
#include <unordered_map>
#include <vector>

// GCC 12 reports a spurious -Wrestrict inside valijson's JSON pointer code
// (std::string::replace inlined at -O2 and up); it is not a real overlap.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wrestrict"
#endif
#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validation_results.hpp>
#include <valijson/validator.hpp>

#include "base/errors.hpp"
#include "config/document.hpp"

namespace arcmas {

using nlohmann::json;

namespace {

// ---------------------------------------------------------------------------
// Small helpers

bool all_digits(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

std::string join(const std::vector<std::string>& items, const std::string& separator) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (i > 0) out += separator;
    out += items[i];
  }
  return out;
}

/** "a", "a or b", "a, b or c" */
std::string join_or(const std::vector<std::string>& items) {
  if (items.size() <= 1) return items.empty() ? std::string() : items.front();
  std::vector<std::string> head(items.begin(), items.end() - 1);
  return join(head, ", ") + " or " + items.back();
}

/** A value as it may appear in a message: JSON, shortened when it is big. */
std::string describe_value(const json& value) {
  constexpr std::size_t kMaxShown = 60;
  std::string text = value.dump();
  if (text.size() <= kMaxShown) return text;
  if (value.is_string()) {
    std::size_t cut = kMaxShown - 10;
    while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;  // not inside a character
    return text.substr(0, cut) + "...\" (" + std::to_string(value.get<std::string>().size()) +
           " characters)";
  }
  if (!(value.is_object() || value.is_array())) return text;
  if (value.is_array()) return "a list of " + std::to_string(value.size()) + " items";
  std::vector<std::string> keys;
  for (const auto& [key, unused] : value.items()) keys.push_back(key);
  return "a map with keys " + join(keys, ", ");
}

/** A value in a list of alternatives: strings bare, anything else as JSON. */
std::string bare(const json& value) { return value.is_string() ? value.get<std::string>() : value.dump(); }

/** A value that is the subject of a message: strings in single quotes. */
std::string quoted(const json& value) {
  return value.is_string() ? "'" + value.get<std::string>() + "'" : describe_value(value);
}

/** Append @p item to @p list unless it is there already (keeps first-seen order). */
template <class T>
void add_unique(std::vector<T>& list, const T& item) {
  if (std::find(list.begin(), list.end(), item) == list.end()) list.push_back(item);
}

/** The value at @p pointer inside @p root, or null when there is none. */
const json& value_at(const json& root, const std::string& pointer) {
  static const json null_value;
  try {
    const json::json_pointer ptr(pointer);
    return root.contains(ptr) ? root.at(ptr) : null_value;
  } catch (const json::exception&) {
    return null_value;
  }
}

// ---------------------------------------------------------------------------
// Finding the parts of a schema that apply at a given place in a document

class SchemaWalker {
 public:
  explicit SchemaWalker(const json& root) : root_(root) {}

  struct Candidate {
    const json* schema;
    bool conditional;  // reached through a branch of anyOf/oneOf/if, so it may not apply
  };

  /** Every schema object that constrains the value at @p pointer inside
   *  @p target: the ones reached through properties, items and so on, with
   *  $ref followed and allOf/anyOf/oneOf/then/else branches included. */
  std::vector<Candidate> candidates(const json& target, const std::string& pointer) const {
    std::vector<Candidate> level;
    expand(root_, level, 0, false);
    const json* value = &target;
    for (const auto& segment : pointer_segments(pointer)) {
      std::vector<Candidate> next;
      for (const auto& c : level) {
        for (const json* child : children(*c.schema, *value, segment)) expand(*child, next, 0, c.conditional);
      }
      level = std::move(next);
      if (value->is_object() && value->contains(segment)) {
        value = &(*value)[segment];
      } else if (value->is_array() && all_digits(segment) && std::stoul(segment) < value->size()) {
        value = &(*value)[std::stoul(segment)];
      } else {
        static const json null_value;
        value = &null_value;
      }
    }
    return level;
  }

  std::vector<const json*> at(const json& target, const std::string& pointer) const {
    std::vector<const json*> out;
    for (const auto& c : candidates(target, pointer)) out.push_back(c.schema);
    return out;
  }

  /** The schema a "$ref" points to (same-document references only). */
  const json* resolve(const std::string& ref) const {
    if (ref == "#") return &root_;
    if (!starts_with(ref, "#/")) return nullptr;
    try {
      const json::json_pointer ptr(ref.substr(1));
      return root_.contains(ptr) ? &root_.at(ptr) : nullptr;
    } catch (const json::exception&) {
      return nullptr;
    }
  }

 private:
  void expand(const json& schema, std::vector<Candidate>& out, int depth, bool conditional) const {
    if (!schema.is_object() || depth > kMaxDepth) return;
    if (auto ref = schema.find("$ref"); ref != schema.end() && ref->is_string()) {
      // In draft 7 the keywords next to "$ref" are ignored, as valijson does.
      if (const json* target = resolve(ref->get<std::string>())) expand(*target, out, depth + 1, conditional);
      return;
    }
    auto seen = std::find_if(out.begin(), out.end(), [&](const Candidate& c) { return c.schema == &schema; });
    if (seen != out.end()) {
      seen->conditional = seen->conditional && conditional;
      return;
    }
    out.push_back(Candidate{&schema, conditional});
    if (auto it = schema.find("allOf"); it != schema.end() && it->is_array()) {
      for (const auto& branch : *it) expand(branch, out, depth + 1, conditional);
    }
    for (const char* key : {"anyOf", "oneOf"}) {
      if (auto it = schema.find(key); it != schema.end() && it->is_array()) {
        for (const auto& branch : *it) expand(branch, out, depth + 1, true);
      }
    }
    for (const char* key : {"then", "else"}) {
      if (auto it = schema.find(key); it != schema.end()) expand(*it, out, depth + 1, true);
    }
  }

  static std::vector<const json*> children(const json& schema, const json& parent, const std::string& segment) {
    std::vector<const json*> out;
    if (parent.is_array() || (!parent.is_object() && all_digits(segment))) {
      auto items = schema.find("items");
      if (items != schema.end() && items->is_object()) {
        out.push_back(&*items);
      } else if (items != schema.end() && items->is_array() && all_digits(segment)) {
        const auto index = std::stoul(segment);
        if (index < items->size()) {
          out.push_back(&(*items)[index]);
        } else if (auto extra = schema.find("additionalItems"); extra != schema.end() && extra->is_object()) {
          out.push_back(&*extra);
        }
      }
      return out;
    }
    bool matched = false;
    if (auto props = schema.find("properties"); props != schema.end() && props->is_object()) {
      if (auto it = props->find(segment); it != props->end()) {
        out.push_back(&*it);
        matched = true;
      }
    }
    if (auto patterns = schema.find("patternProperties"); patterns != schema.end() && patterns->is_object()) {
      for (const auto& [pattern, sub] : patterns->items()) {
        if (pattern_matches(pattern, segment)) {
          out.push_back(&sub);
          matched = true;
        }
      }
    }
    if (!matched) {
      if (auto extra = schema.find("additionalProperties"); extra != schema.end() && extra->is_object()) {
        out.push_back(&*extra);
      }
    }
    return out;
  }

 public:
  static bool pattern_matches(const std::string& pattern, const std::string& text) {
    // Compiling a std::regex with a bracket expression costs about a
    // millisecond, and the same few patterns come back for every key of
    // every document: compile each once per thread (none for a bad one).
    thread_local std::unordered_map<std::string, std::optional<std::regex>> compiled;
    auto it = compiled.find(pattern);
    if (it == compiled.end()) {
      std::optional<std::regex> re;
      try {
        re.emplace(pattern);
      } catch (const std::regex_error&) {
      }
      it = compiled.emplace(pattern, std::move(re)).first;
    }
    if (!it->second) return false;
    try {
      return std::regex_search(text, *it->second);
    } catch (const std::regex_error&) {  // e.g. a search too complex for the library
      return false;
    }
  }

 private:
  static constexpr int kMaxDepth = 64;
  const json& root_;
};

// ---------------------------------------------------------------------------
// valijson's failures, classified

enum class Kind {
  wrapper,     // "failed to validate item #3": a child failure says more
  combinator,  // no (or more than one) branch of anyOf/oneOf matched
  ambiguous,   // oneOf matched more than one branch
  additional,  // a key the schema does not allow
  required,    // a key that must be there is not
  type,
  enumeration,
  constant,
  minimum,
  exclusive_minimum,
  maximum,
  exclusive_maximum,
  pattern,
  size,  // too few or too many items, characters or keys
  other,
};

Kind classify(const std::string& text) {
  static const std::vector<std::pair<std::string, Kind>> prefixes = {
      {"Failed to validate against any schemas allowed by anyOf", Kind::combinator},
      {"Failed to validate against any child schemas allowed by oneOf", Kind::combinator},
      {"Failed to validate against exactly one child schema", Kind::ambiguous},
      {"Failed to validate against child schema #", Kind::wrapper},
      {"Failed to validate against schema associated with", Kind::wrapper},
      {"Failed to validate against additional properties schema", Kind::wrapper},
      {"Failed to validate against a conditional schema", Kind::wrapper},
      {"Failed to validate item #", Kind::wrapper},
      {"Object contains a property that could not be validated", Kind::additional},
      {"Missing required property '", Kind::required},
      {"Value type not permitted by 'type' constraint", Kind::type},
      {"Failed to match against any enum values", Kind::enumeration},
      {"Failed to match expected value set by 'const'", Kind::constant},
      {"Expected number greater than or equal to", Kind::minimum},
      {"Expected number greater than", Kind::exclusive_minimum},
      {"Expected number less than or equal to", Kind::maximum},
      {"Expected number less than", Kind::exclusive_maximum},
      {"Failed to match regex specified by 'pattern'", Kind::pattern},
      {"Array should contain no", Kind::size},
      {"Array contains more items than allowed", Kind::size},
      {"String should be no", Kind::size},
      {"Object should have no", Kind::size},
  };
  for (const auto& [prefix, kind] : prefixes) {
    if (starts_with(text, prefix)) return kind;
  }
  return Kind::other;
}

struct Failure {
  std::string pointer;  // relative to the validated value
  Kind kind{Kind::other};
  std::string text;  // valijson's description
  std::string key;   // the unknown key (additional) or the missing one (required)
  std::size_t order{0};
};

/** valijson's context ["<root>", "[solver]", "[3]"] as a JSON pointer;
 *  the document decides whether "[3]" is a list index or a key named "3". */
std::string context_to_pointer(const json& target, const std::vector<std::string>& context) {
  std::string pointer;
  const json* value = &target;
  static const json null_value;
  for (std::size_t i = 1; i < context.size(); ++i) {
    std::string segment = context[i];
    if (segment.size() >= 2 && segment.front() == '[' && segment.back() == ']') {
      segment = segment.substr(1, segment.size() - 2);
    }
    pointer = child_pointer(pointer, segment);
    if (value->is_array() && all_digits(segment) && std::stoul(segment) < value->size()) {
      value = &(*value)[std::stoul(segment)];
    } else if (value->is_object() && value->contains(segment)) {
      value = &(*value)[segment];
    } else {
      value = &null_value;
    }
  }
  return pointer;
}

std::string text_between(const std::string& text, const std::string& open, const std::string& close) {
  const auto start = text.find(open);
  if (start == std::string::npos) return {};
  const auto from = start + open.size();
  const auto end = text.rfind(close);
  if (end == std::string::npos || end < from) return {};
  return text.substr(from, end - from);
}

std::size_t depth_of(const std::string& pointer) {
  return static_cast<std::size_t>(std::count(pointer.begin(), pointer.end(), '/'));
}

// ---------------------------------------------------------------------------
// Turning a failure into a message

class MessageWriter {
 public:
  MessageWriter(const json& schema, const json& target) : walker_(schema), target_(target) {}

  /** Keys of the object at @p pointer that no applicable schema allows. */
  std::vector<std::string> unknown_keys(const std::string& pointer) const {
    const json& object = value_at(target_, pointer);
    std::vector<std::string> out;
    if (!object.is_object()) return out;
    const auto schemas = walker_.at(target_, pointer);
    if (schemas.empty()) return out;
    const auto allowed = allowed_keys(schemas);
    std::vector<std::string> patterns;
    for (const json* s : schemas) {
      if (auto it = s->find("patternProperties"); it != s->end() && it->is_object()) {
        for (const auto& [pattern, unused] : it->items()) patterns.push_back(pattern);
      }
    }
    for (const auto& [key, unused] : object.items()) {
      if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
      if (std::any_of(patterns.begin(), patterns.end(),
                      [&](const std::string& p) { return SchemaWalker::pattern_matches(p, key); })) {
        continue;
      }
      out.push_back(key);
    }
    return out;
  }

  std::string message(const Failure& failure) const {
    const json& value = value_at(target_, failure.pointer);
    const auto schemas = walker_.at(target_, failure.pointer);
    switch (failure.kind) {
      case Kind::additional: {
        const std::string parent = failure.pointer.substr(0, failure.pointer.rfind('/'));
        auto allowed = allowed_keys(walker_.at(target_, parent));
        std::sort(allowed.begin(), allowed.end());
        std::string out = "unknown key '" + failure.key + "'";
        if (!allowed.empty()) out += "; expected one of " + join(allowed, ", ");
        return out;
      }
      case Kind::required:
        return "missing required key '" + failure.key + "'";
      case Kind::type: {
        std::vector<std::string> types;
        for (const json* s : schemas) {
          if (auto it = s->find("type"); it != s->end()) {
            if (it->is_string()) add_unique(types, it->get<std::string>());
            if (it->is_array()) {
              for (const auto& t : *it) {
                if (t.is_string()) add_unique(types, t.get<std::string>());
              }
            }
          }
        }
        return "expected " + (types.empty() ? std::string("another type") : join_or(types)) + ", got " +
               describe_value(value);
      }
      case Kind::enumeration: {
        std::vector<std::string> allowed;
        for (const json* s : schemas) {
          if (auto it = s->find("enum"); it != s->end() && it->is_array()) {
            for (const auto& v : *it) add_unique(allowed, bare(v));
          }
        }
        return quoted(value) + " is not one of " + join(allowed, ", ");
      }
      case Kind::constant: {
        for (const json* s : schemas) {
          if (auto it = s->find("const"); it != s->end()) return "expected " + it->dump() + ", got " + describe_value(value);
        }
        return "got " + describe_value(value) + ", which is not the value required here";
      }
      case Kind::minimum:
        return describe_value(value) + " is less than the minimum " + bound(schemas, "minimum", "exclusiveMinimum", failure);
      case Kind::exclusive_minimum:
        return describe_value(value) + " must be greater than " +
               bound(schemas, "exclusiveMinimum", "minimum", failure) + " (exclusive minimum)";
      case Kind::maximum:
        return describe_value(value) + " is greater than the maximum " + bound(schemas, "maximum", "exclusiveMaximum", failure);
      case Kind::exclusive_maximum:
        return describe_value(value) + " must be less than " +
               bound(schemas, "exclusiveMaximum", "maximum", failure) + " (exclusive maximum)";
      case Kind::pattern: {
        for (const json* s : schemas) {
          if (!s->contains("pattern")) continue;
          // A description that names what the pattern allows ("an
          // identifier: letters, digits and ...") says it best; one written
          // as sentences (a plugin's, ending in '.') would read oddly after
          // "expected", so the pattern itself is named instead.
          if (auto d = s->find("description"); d != s->end() && d->is_string() && !d->get<std::string>().empty() &&
                                               d->get<std::string>().back() != '.') {
            return "expected " + d->get<std::string>() + ", got " + describe_value(value);
          }
          return describe_value(value) + " does not match the pattern " + (*s)["pattern"].dump();
        }
        return describe_value(value) + " does not match the required pattern";
      }
      case Kind::size:
        return size_message(failure, value, schemas);
      case Kind::combinator:
      case Kind::ambiguous:
        return alternatives(failure, value, schemas);
      case Kind::wrapper:
      case Kind::other:
        break;
    }
    std::string text = failure.text;
    if (!text.empty() && text.back() == '.') text.pop_back();
    if (!text.empty() && text[0] >= 'A' && text[0] <= 'Z') text[0] = static_cast<char>(text[0] - 'A' + 'a');
    return text + " (got " + describe_value(value) + ")";
  }

 private:
  static std::vector<std::string> allowed_keys(const std::vector<const json*>& schemas) {
    std::vector<std::string> keys;
    for (const json* s : schemas) {
      if (auto props = s->find("properties"); props != s->end() && props->is_object()) {
        for (const auto& [key, unused] : props->items()) add_unique(keys, key);
      }
    }
    return keys;
  }

  /** The bound named @p primary in the applicable schemas (draft 4 style
   *  boolean exclusive bounds keep the number under @p fallback). */
  static std::string bound(const std::vector<const json*>& schemas, const char* primary, const char* fallback,
                           const Failure& failure) {
    for (const json* s : schemas) {
      if (auto it = s->find(primary); it != s->end() && it->is_number()) return it->dump();
    }
    for (const json* s : schemas) {
      if (auto it = s->find(fallback); it != s->end() && it->is_number()) return it->dump();
    }
    return text_between(failure.text, " to ", "") + text_between(failure.text, " than ", "");
  }

  static std::string size_message(const Failure& failure, const json& value, const std::vector<const json*>& schemas) {
    const std::string& text = failure.text;
    const bool fewer = text.find("fewer") != std::string::npos;
    std::string count;
    if (const auto than = text.find("than "); than != std::string::npos) {
      for (auto i = than + 5; i < text.size() && text[i] >= '0' && text[i] <= '9'; ++i) count += text[i];
    }
    if (count.empty()) {
      // Too many items for a tuple-style "items" list without additionalItems.
      for (const json* s : schemas) {
        if (auto it = s->find("items"); it != s->end() && it->is_array()) count = std::to_string(it->size());
      }
    }
    std::string unit = "items";
    if (starts_with(text, "String")) unit = "characters";
    if (starts_with(text, "Object")) unit = "keys";
    if (unit == "characters" && fewer && count == "1") return "must not be empty";
    if (count == "1") unit.pop_back();
    std::string expected = (fewer ? "at least " : "at most ") + count + " " + unit;
    for (const json* s : schemas) {
      if (auto d = s->find("description"); d != s->end() && d->is_string()) {
        expected = d->get<std::string>() + " with " + expected;
        break;
      }
    }
    return "expected " + expected + ", got " + describe_value(value);
  }

  /** A short name for one branch of an anyOf/oneOf. */
  std::string branch_name(const json& branch, int depth = 0) const {
    if (!branch.is_object()) return branch.dump();
    if (auto d = branch.find("description"); d != branch.end() && d->is_string()) return d->get<std::string>();
    if (auto ref = branch.find("$ref"); ref != branch.end() && ref->is_string()) {
      const std::string name = ref->get<std::string>();
      if (const json* target = walker_.resolve(name); target != nullptr && depth < 8) {
        if (target->contains("description")) return branch_name(*target, depth + 1);
      }
      return name.substr(name.rfind('/') + 1);
    }
    if (auto e = branch.find("enum"); e != branch.end() && e->is_array()) {
      std::vector<std::string> values;
      for (const auto& v : *e) values.push_back(bare(v));
      return values.size() == 1 ? values.front() : "one of " + join(values, ", ");
    }
    if (auto c = branch.find("const"); c != branch.end()) return bare(*c);
    if (auto r = branch.find("required"); r != branch.end() && r->is_array() && !r->empty()) {
      std::vector<std::string> keys;
      for (const auto& k : *r) keys.push_back("'" + bare(k) + "'");
      return "a map with " + std::string(keys.size() == 1 ? "key " : "keys ") + join(keys, ", ");
    }
    if (auto t = branch.find("type"); t != branch.end()) {
      if (t->is_string()) return t->get<std::string>();
      std::vector<std::string> types;
      for (const auto& v : *t) types.push_back(bare(v));
      return join_or(types);
    }
    return "a matching value";
  }

  /** A branch that only requires keys ({"required": [...]} perhaps with
   *  "type": "object"): its required keys; otherwise nothing. */
  static std::vector<std::string> required_only(const json& branch) {
    std::vector<std::string> keys;
    if (!branch.is_object()) return {};
    for (const auto& [key, value] : branch.items()) {
      if (key == "required" && value.is_array()) {
        for (const auto& k : value) {
          if (k.is_string()) keys.push_back(k.get<std::string>());
        }
      } else if (key == "type" && value == "object") {
      } else if (key != "description" && key != "title") {
        return {};
      }
    }
    return keys;
  }

  /** A branch that only names types, none of which is "object". */
  static bool non_object_type_only(const json& branch) {
    if (!branch.is_object() || !branch.contains("type")) return false;
    for (const auto& [key, value] : branch.items()) {
      if (key == "type") {
        if (value == "object" || (value.is_array() && std::find(value.begin(), value.end(), "object") != value.end())) {
          return false;
        }
      } else if (key != "description" && key != "title") {
        return false;
      }
    }
    return true;
  }

  std::string alternatives(const Failure& failure, const json& value, const std::vector<const json*>& schemas) const {
    const bool ambiguous = failure.kind == Kind::ambiguous;
    const bool one_of = ambiguous || failure.text.find("oneOf") != std::string::npos;
    const json* owner = nullptr;
    for (const json* s : schemas) {
      if (auto it = s->find(one_of ? "oneOf" : "anyOf"); it != s->end() && it->is_array()) {
        owner = s;
        break;
      }
    }
    const std::string got = ", got " + describe_value(value);
    if (owner == nullptr) return (ambiguous ? "matches more than one allowed form" : "matches none of the allowed forms") + got;
    const json& branches = (*owner)[one_of ? "oneOf" : "anyOf"];

    // "Exactly one of these keys": say which keys are missing or clash.
    if (value.is_object()) {
      std::vector<std::string> keys;
      bool keyed = true;
      for (const auto& branch : branches) {
        const auto required = required_only(branch);
        if (!required.empty()) {
          for (const auto& k : required) add_unique(keys, k);
        } else if (!non_object_type_only(branch)) {
          keyed = false;
        }
      }
      if (keyed && !keys.empty()) {
        std::vector<std::string> present;
        for (const auto& k : keys) {
          if (value.contains(k)) present.push_back("'" + k + "'");
        }
        std::vector<std::string> all;
        for (const auto& k : keys) all.push_back("'" + k + "'");
        if (present.empty()) {
          return keys.size() <= 2 ? "missing required key " + join_or(all)
                                  : "expected one of the keys " + join(keys, ", ");
        }
        if (ambiguous && present.size() > 1) {
          return "keys " + join(present, ", ") + " cannot be used together; give exactly one of " + join(keys, ", ");
        }
      }
    }

    std::string expected;
    if (auto d = owner->find("description"); d != owner->end() && d->is_string()) {
      expected = d->get<std::string>();
    } else {
      std::vector<std::string> names;
      for (const auto& branch : branches) add_unique(names, branch_name(branch));
      expected = (one_of ? "exactly one of: " : "one of: ") + join(names, "; ");
    }
    return "expected " + expected + got + (ambiguous ? " (it matches more than one form)" : "");
  }

  SchemaWalker walker_;
  const json& target_;
};

}  // namespace

// ---------------------------------------------------------------------------
// A oneOf/anyOf whose branches are told apart by their keys

namespace {

/** The object branch of @p branches (each resolved through $ref) whose
 *  required keys @p value has, if exactly one has them all: the form the
 *  value means to take. */
const json* keyed_branch(const SchemaWalker& walker, const json& branches, const json& value) {
  if (!value.is_object() || !branches.is_array()) return nullptr;
  const json* chosen = nullptr;
  for (const auto& b : branches) {
    const json* branch = &b;
    for (int hops = 0; hops < 8 && branch->is_object() && branch->contains("$ref") && branch->at("$ref").is_string(); ++hops) {
      const json* target = walker.resolve(branch->at("$ref").get<std::string>());
      if (target == nullptr) break;
      branch = target;
    }
    if (!branch->is_object()) continue;
    const auto it = branch->find("required");
    if (it == branch->end() || !it->is_array() || it->empty()) continue;
    const bool all_present = std::all_of(it->begin(), it->end(), [&](const json& k) {
      return k.is_string() && value.contains(k.get<std::string>());
    });
    if (!all_present) continue;
    if (chosen != nullptr) return nullptr;  // two forms fit: nothing to choose
    chosen = branch;
  }
  return chosen;
}

/** Whether @p branch names @p key (in "required" or "properties"). */
bool branch_names(const json& branch, const std::string& key) {
  if (auto r = branch.find("required"); r != branch.end() && r->is_array())
    if (std::find(r->begin(), r->end(), key) != r->end()) return true;
  if (auto p = branch.find("properties"); p != branch.end() && p->is_object()) return p->contains(key);
  return false;
}

/** Drop the failures that only say a value is not some other form than the
 *  one its keys choose: where a oneOf/anyOf failed on an object that has
 *  exactly one branch's required keys, the unknown-key complaints about
 *  that branch's keys and the missing-key complaints about the other
 *  branches' keys come from the other branches. What remains is what is
 *  wrong with the value in its own form (e.g. rate_limit: -10 is below its
 *  minimum, not an unknown key). */
void keep_the_chosen_form(const SchemaWalker& walker, const json& target, std::vector<Failure>& failures) {
  std::vector<Failure> kept;
  std::set<std::string> done;
  for (const auto& f : failures) {
    if (f.kind != Kind::combinator || !done.insert(f.pointer).second) continue;
    const json& value = value_at(target, f.pointer);
    for (const auto& c : walker.candidates(target, f.pointer)) {
      for (const char* key : {"oneOf", "anyOf"}) {
        const auto it = c.schema->find(key);
        if (it == c.schema->end()) continue;
        const json* form = keyed_branch(walker, *it, value);
        if (form == nullptr) continue;
        // Only if the chosen form has complaints of its own to report.
        std::vector<Failure> filtered;
        for (const auto& g : failures) {
          const bool other_form =
              (g.kind == Kind::required && g.pointer == f.pointer && !branch_names(*form, g.key)) ||
              (g.kind == Kind::additional && g.pointer == child_pointer(f.pointer, g.key) &&
               branch_names(*form, g.key));
          if (!other_form) filtered.push_back(g);
        }
        const bool own = std::any_of(filtered.begin(), filtered.end(), [&](const Failure& g) {
          return g.kind != Kind::wrapper && g.kind != Kind::combinator && g.kind != Kind::ambiguous &&
                 starts_with(g.pointer, f.pointer) && g.pointer.size() > f.pointer.size();
        });
        if (!own) continue;
        // The combinator at this place no longer speaks for the value.
        filtered.erase(std::remove_if(filtered.begin(), filtered.end(),
                                      [&](const Failure& g) {
                                        return g.pointer == f.pointer &&
                                               (g.kind == Kind::combinator || g.kind == Kind::ambiguous);
                                      }),
                       filtered.end());
        failures = std::move(filtered);
        keep_the_chosen_form(walker, target, failures);  // nested keyed forms
        return;
      }
    }
  }
}

}  // namespace

// ---------------------------------------------------------------------------

namespace {

std::string non_finite_text(double x) {
  if (std::isnan(x)) return ".nan";
  return x < 0 ? "-.inf" : ".inf";
}

// A JSON Schema "number" admits NaN and infinity, which would switch noise
// off or reach the integrator; a key that means to accept them says so with
// "x-arcmas-non-finite": true.
void refuse_non_finite(const Document& doc, const SchemaWalker& walker, const json& target,
                       const std::string& base, const json& value, const std::string& at) {
  if (value.is_object()) {
    for (const auto& [key, child] : value.items()) refuse_non_finite(doc, walker, target, base, child, child_pointer(at, key));
  } else if (value.is_array()) {
    for (std::size_t i = 0; i < value.size(); ++i)
      refuse_non_finite(doc, walker, target, base, value[i], child_pointer(at, std::to_string(i)));
  } else if (value.is_number_unsigned() &&
             value.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
    // valijson reads integers as signed 64-bit: this one would be checked
    // as a negative number.
    throw ConfigError(locate(doc.map, base + at,
                             value.dump() + " is too large; expected an integer of at most " +
                                 std::to_string(std::numeric_limits<std::int64_t>::max())));
  } else if (value.is_number_float() && !std::isfinite(value.get<double>())) {
    for (const auto& c : walker.candidates(target, at)) {
      if (auto it = c.schema->find("x-arcmas-non-finite"); it != c.schema->end() && *it == true) return;
    }
    throw ConfigError(locate(doc.map, base + at,
                             "got " + non_finite_text(value.get<double>()) + "; expected a finite number"));
  }
}

}  // namespace

namespace {

/** @p schema compiled, once per process for each distinct schema: a sweep
 *  reads every run's manifest against one schema, and a run's agents of one
 *  plugin share their parameter schema. Compiling took longer than
 *  validating. A compiled schema is only read after this, so threads share
 *  it; a schema that does not compile throws and is not kept. */
std::shared_ptr<const valijson::Schema> compiled_schema(const json& schema) {
  static std::mutex mutex;
  static std::map<std::string, std::shared_ptr<const valijson::Schema>, std::less<>> cache;
  std::string key = schema.dump();
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (const auto it = cache.find(key); it != cache.end()) return it->second;
  }
  auto compiled = std::make_shared<valijson::Schema>();
  valijson::SchemaParser parser(valijson::SchemaParser::kDraft7);
  valijson::adapters::NlohmannJsonAdapter schema_adapter(schema);
  parser.populateSchema(schema_adapter, *compiled);
  std::lock_guard<std::mutex> lock(mutex);
  return cache.emplace(std::move(key), std::move(compiled)).first->second;
}

}  // namespace

void validate_against(const Document& doc, const json& schema, const std::string& pointer) {
  const json& target = value_at(doc.json, pointer);
  refuse_non_finite(doc, SchemaWalker(schema), target, pointer, target, "");

  std::shared_ptr<const valijson::Schema> compiled;
  try {
    compiled = compiled_schema(schema);
  } catch (const std::exception& e) {
    throw ConfigError(locate(doc.map, pointer, std::string("invalid JSON Schema: ") + e.what()));
  }

  // One validator per thread: it keeps the regular expressions of the
  // schemas' "pattern" keys compiled from one document to the next.
  thread_local valijson::Validator validator(valijson::Validator::kStrongTypes);
  valijson::ValidationResults results;
  valijson::adapters::NlohmannJsonAdapter target_adapter(target);
  try {
    if (validator.validate(*compiled, target_adapter, &results)) return;
  } catch (const std::exception& e) {
    // e.g. a "pattern" that is not a valid regular expression
    throw ConfigError(locate(doc.map, pointer, std::string("invalid JSON Schema: ") + e.what()));
  }

  MessageWriter writer(schema, target);
  std::vector<Failure> failures;
  std::set<std::string> unknown_done;  // objects whose unknown keys are listed already
  std::size_t order = 0;
  for (const auto& error : results) {
    Failure f;
    f.pointer = context_to_pointer(target, error.context);
    f.text = error.description;
    f.kind = classify(error.description);
    f.order = order++;
    if (f.kind == Kind::additional) {
      // One failure per offending key, each placed at the key itself.
      if (!unknown_done.insert(f.pointer).second) continue;
      auto keys = writer.unknown_keys(f.pointer);
      if (keys.empty()) {
        const std::string named = text_between(f.text, "constraints: '", "'.");
        if (!named.empty()) keys.push_back(named);
      }
      if (keys.empty()) {
        f.kind = Kind::other;
        failures.push_back(f);
        continue;
      }
      const std::string parent = f.pointer;
      for (const auto& key : keys) {
        f.key = key;
        f.pointer = child_pointer(parent, key);
        f.order = order++;
        failures.push_back(f);
      }
      continue;
    }
    if (f.kind == Kind::required) f.key = text_between(f.text, "property '", "'.");
    failures.push_back(f);
  }

  keep_the_chosen_form(SchemaWalker(schema), target, failures);

  // The most specific failure: deepest, then earliest in the file.
  const auto where = [&](const Failure& f) {
    const auto loc = doc.map.find(pointer + f.pointer);
    return loc ? std::make_pair(loc->line, loc->column) : std::make_pair(0, 0);
  };
  std::vector<const Failure*> ranked;
  for (const auto& f : failures) {
    if (f.kind != Kind::wrapper) ranked.push_back(&f);
  }
  if (ranked.empty()) {
    for (const auto& f : failures) ranked.push_back(&f);
  }
  if (ranked.empty()) throw ConfigError(locate(doc.map, pointer, "does not match its schema"));
  std::stable_sort(ranked.begin(), ranked.end(), [&](const Failure* a, const Failure* b) {
    const auto da = depth_of(a->pointer);
    const auto db = depth_of(b->pointer);
    if (da != db) return da > db;
    return where(*a) < where(*b);
  });
  const Failure* best = ranked.front();

  // When anyOf/oneOf failed right here, the branches' separate complaints
  // mislead; describe the alternatives instead.
  std::vector<Failure> same_place;
  for (const auto& f : failures) {
    if (f.pointer == best->pointer) same_place.push_back(f);
  }
  // A key the schema always requires is the plainest problem; report it
  // before any anyOf/oneOf at the same place.
  std::set<std::string> always_required;
  for (const auto& c : SchemaWalker(schema).candidates(target, best->pointer)) {
    if (c.conditional) continue;
    if (auto it = c.schema->find("required"); it != c.schema->end() && it->is_array()) {
      for (const auto& k : *it) {
        if (k.is_string()) always_required.insert(k.get<std::string>());
      }
    }
  }
  for (const auto& f : same_place) {
    if (f.kind == Kind::required && always_required.count(f.key) != 0) {
      throw ConfigError(locate(doc.map, pointer + f.pointer, writer.message(f)));
    }
  }
  for (const auto& f : same_place) {
    if (f.kind == Kind::combinator || f.kind == Kind::ambiguous) {
      // Prefer the outermost combinator at this place (valijson reports it last).
      const Failure* outer = &f;
      for (const auto& g : same_place) {
        if ((g.kind == Kind::combinator || g.kind == Kind::ambiguous) && g.order > outer->order) outer = &g;
      }
      best = outer;
      break;
    }
  }
  Failure chosen = *best;
  throw ConfigError(locate(doc.map, pointer + chosen.pointer, writer.message(chosen)));
}

json load_schema_file(const std::filesystem::path& path) {
  const std::string name = path.string();
  const std::string text = read_text_file(path);
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    throw ConfigError(name + ": schema does not parse: " + e.what());
  }
}

}  // namespace arcmas
