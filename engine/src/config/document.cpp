// YAML loading, merging, command-line overrides and error location for
// configuration documents. Schema validation lives in schema_validation.cpp.
#include "config/document.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <regex>
#include <set>
#include <sstream>
#include <system_error>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "config/config_error.hpp"

namespace arcmas {

using nlohmann::json;

std::string escape_pointer_segment(const std::string& segment) {
  return (json::json_pointer() / segment).to_string().substr(1);
}

std::string child_pointer(const std::string& parent, const std::string& segment) {
  return parent + (json::json_pointer() / segment).to_string();
}

std::vector<std::string> pointer_segments(const std::string& pointer) {
  std::vector<std::string> out;
  try {
    json::json_pointer p(pointer);
    for (; !p.empty(); p.pop_back()) out.push_back(p.back());
    std::reverse(out.begin(), out.end());
    return out;
  } catch (const json::parse_error&) {
    // Some callers join unescaped names into pointers; their errors must
    // still be reportable.
  }
  out.clear();
  std::size_t start = !pointer.empty() && pointer[0] == '/' ? 1 : 0;
  for (;;) {
    const auto slash = pointer.find('/', start);
    out.push_back(pointer.substr(start, slash == std::string::npos ? std::string::npos : slash - start));
    if (slash == std::string::npos) return out;
    start = slash + 1;
  }
}

// ---------------------------------------------------------------------------
// SourceMap

void SourceMap::set(const std::string& pointer, SourceLocation where) {
  entries_[pointer] = std::move(where);
}

std::optional<SourceLocation> SourceMap::find(const std::string& pointer) const {
  std::string current = pointer;
  for (;;) {
    if (auto it = entries_.find(current); it != entries_.end()) return it->second;
    if (current.empty()) return std::nullopt;
    const auto slash = current.rfind('/');
    current = slash == std::string::npos ? std::string() : current.substr(0, slash);
  }
}

void SourceMap::merge(const SourceMap& other) {
  for (const auto& [pointer, where] : other.entries_) entries_[pointer] = where;
}

void SourceMap::erase_below(const std::string& pointer) {
  if (pointer.empty()) {
    entries_.clear();
    return;
  }
  entries_.erase(pointer);
  // Every key that starts with "pointer/" sorts into one contiguous run.
  const std::string prefix = pointer + "/";
  auto it = entries_.lower_bound(prefix);
  while (it != entries_.end() && it->first.compare(0, prefix.size(), prefix) == 0) {
    it = entries_.erase(it);
  }
}

// ---------------------------------------------------------------------------
// Helpers

namespace {

bool all_digits(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
  }
  return true;
}

SourceLocation location_of(const std::string& file, const YAML::Mark& mark, bool positions_known) {
  SourceLocation where{file, 0, 0};
  if (positions_known && !mark.is_null() && mark.line >= 0) {
    where.line = mark.line + 1;
    where.column = mark.column >= 0 ? mark.column + 1 : 0;
  }
  return where;
}

std::string prefix_of(const SourceLocation& where) {
  std::string out = where.file;
  if (where.line > 0) {
    out += ':';
    out += std::to_string(where.line);
    if (where.column > 0) {
      out += ':';
      out += std::to_string(where.column);
    }
  }
  return out;
}

/** Read a plain (unquoted) scalar the way the YAML 1.2 core schema does. */
json resolve_plain_scalar(const std::string& text) {
  if (text.empty() || text == "~" || text == "null" || text == "Null" || text == "NULL") return nullptr;
  if (text == "true" || text == "True" || text == "TRUE") return true;
  if (text == "false" || text == "False" || text == "FALSE") return false;

  static const std::regex decimal_int("[-+]?[0-9]+");
  static const std::regex hex_int("0x[0-9a-fA-F]+");
  static const std::regex octal_int("0o[0-7]+");
  static const std::regex decimal_float("[-+]?(\\.[0-9]+|[0-9]+(\\.[0-9]*)?)([eE][-+]?[0-9]+)?");
  static const std::regex infinity("[-+]?\\.(inf|Inf|INF)");
  static const std::regex not_a_number("\\.(nan|NaN|NAN)");

  const char* first = text.data();
  const char* last = text.data() + text.size();

  if (std::regex_match(text, decimal_int)) {
    const bool negative = text[0] == '-';
    const char* digits = (text[0] == '+' || text[0] == '-') ? first + 1 : first;
    std::uint64_t magnitude = 0;
    auto [end, ec] = std::from_chars(digits, last, magnitude);
    if (ec == std::errc() && end == last) {
      if (!negative) {
        if (magnitude <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
          return static_cast<std::int64_t>(magnitude);
        }
        return magnitude;
      }
      if (magnitude <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()) + 1U) {
        return static_cast<std::int64_t>(0U - magnitude);
      }
    }
    // Too large for 64 bits: fall through and read it as a double.
  }
  if (std::regex_match(text, hex_int) || std::regex_match(text, octal_int)) {
    std::uint64_t value = 0;
    const int base = text[1] == 'x' ? 16 : 8;
    auto [end, ec] = std::from_chars(first + 2, last, value, base);
    if (ec == std::errc() && end == last) {
      if (value <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
        return static_cast<std::int64_t>(value);
      }
      return value;
    }
    return text;
  }
  if (std::regex_match(text, decimal_float)) {
    const char* start = text[0] == '+' ? first + 1 : first;
    double value = 0.0;
    auto [end, ec] = std::from_chars(start, last, value);
    // A value outside the range of a double stays a string, which the
    // schema then rejects with the text as written.
    if (ec == std::errc() && end == last) return value;
    return text;
  }
  if (std::regex_match(text, infinity)) {
    return text[0] == '-' ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
  }
  if (std::regex_match(text, not_a_number)) return std::numeric_limits<double>::quiet_NaN();
  return text;
}

/** Turns a yaml-cpp node tree into JSON, recording where every node was. */
class YamlConverter {
 public:
  YamlConverter(std::string file, SourceMap& map, bool positions_known)
      : file_(std::move(file)), map_(map), positions_known_(positions_known) {}

  /** Convert @p node, which lives at @p pointer; the caller has recorded
   *  the location of @p pointer itself. */
  json convert(const YAML::Node& node, const std::string& pointer) {
    // An alias inside its own anchor makes yaml-cpp build a cycle.
    for (const auto& open : open_) {
      if (open.is(node)) fail(node.Mark(), pointer, "an alias refers to a node that contains it");
    }
    if (open_.size() > kMaxDepth) fail(node.Mark(), pointer, "nesting is too deep");
    open_.push_back(node);
    json out = convert_node(node, pointer);
    open_.pop_back();
    return out;
  }

  [[noreturn]] void fail(const YAML::Mark& mark, const std::string& pointer, const std::string& message) const {
    throw ConfigError(prefix_of(location_of(file_, mark, positions_known_)) + ": " + pointer_to_key(pointer) +
                      ": " + message);
  }

 private:
  static constexpr std::size_t kMaxDepth = 256;

  json convert_node(const YAML::Node& node, const std::string& pointer) {
    switch (node.Type()) {
      case YAML::NodeType::Undefined:
      case YAML::NodeType::Null:
        return nullptr;
      case YAML::NodeType::Scalar:
        return scalar(node);
      case YAML::NodeType::Sequence: {
        json out = json::array();
        std::size_t index = 0;
        for (const auto& item : node) {
          const std::string child = child_pointer(pointer, std::to_string(index++));
          map_.set(child, location_of(file_, item.Mark(), positions_known_));
          out.push_back(convert(item, child));
        }
        return out;
      }
      case YAML::NodeType::Map: {
        json out = json::object();
        std::map<std::string, YAML::Mark> seen;
        for (const auto& entry : node) {
          const YAML::Node& key = entry.first;
          if (!key.IsScalar()) {
            fail(key.Mark(), pointer, "mapping keys must be plain scalars, not a sequence, map or null");
          }
          const std::string name = key.Scalar();
          const std::string child = child_pointer(pointer, name);
          if (auto [it, inserted] = seen.emplace(name, key.Mark()); !inserted) {
            std::string message = "duplicate key '" + name + "'";
            const auto first = location_of(file_, it->second, positions_known_);
            if (first.line > 0) {
              message += " (first given at line " + std::to_string(first.line) + ", column " +
                         std::to_string(first.column) + ")";
            }
            fail(key.Mark(), child, message);
          }
          map_.set(child, location_of(file_, key.Mark(), positions_known_));
          out[name] = convert(entry.second, child);
        }
        return out;
      }
    }
    return nullptr;
  }

  static json scalar(const YAML::Node& node) {
    const std::string& tag = node.Tag();
    // "!" marks a quoted or block scalar; an explicit !!str keeps it a string too.
    if (tag == "!" || tag == "tag:yaml.org,2002:str") return node.Scalar();
    json value = resolve_plain_scalar(node.Scalar());
    if (tag == "tag:yaml.org,2002:float" && value.is_number_integer()) return value.get<double>();
    return value;
  }

  std::string file_;
  SourceMap& map_;
  bool positions_known_;
  std::vector<YAML::Node> open_;  // the nodes being converted, outermost first
};

/** Parse @p text as one YAML document (an empty text gives a null node). */
YAML::Node parse_single_document(const std::string& text, const std::string& name) {
  std::vector<YAML::Node> documents;
  try {
    documents = YAML::LoadAll(text);
  } catch (const YAML::Exception& e) {
    std::string where = name;
    if (!e.mark.is_null()) where = prefix_of(location_of(name, e.mark, true));
    throw ConfigError(where + ": " + e.msg);
  }
  if (documents.empty()) return YAML::Node();
  if (documents.size() > 1) {
    throw ConfigError(prefix_of(location_of(name, documents[1].Mark(), true)) +
                      ": expected a single YAML document, found another one here");
  }
  return documents.front();
}

}  // namespace


// ---------------------------------------------------------------------------
// Loading

Document load_yaml_text(const std::string& text, const std::string& name) {
  const YAML::Node root = parse_single_document(text, name);
  Document doc;
  SourceLocation root_where = location_of(name, root.Mark(), true);
  if (root_where.line == 0) root_where = SourceLocation{name, 1, 1};
  doc.map.set("", root_where);
  YamlConverter converter(name, doc.map, true);
  doc.json = converter.convert(root, "");
  // An empty file (or one holding only comments) is an empty document.
  if (doc.json.is_null()) doc.json = json::object();
  return doc;
}

std::string read_text_file(const std::filesystem::path& path) {
  const std::string name = path.string();
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw ConfigError(name + ": cannot open file (it is a directory)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(name + ": cannot open file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ConfigError(name + ": cannot read file");
  return text.str();
}

Document load_yaml_file(const std::filesystem::path& path) {
  return load_yaml_text(read_text_file(path), path.string());
}

// ---------------------------------------------------------------------------
// Merging

namespace {

void merge_value(json& base, SourceMap& base_map, const json& overlay, const std::string& pointer) {
  if (base.is_object() && overlay.is_object()) {
    for (const auto& [key, value] : overlay.items()) {
      const std::string child = child_pointer(pointer, key);
      if (auto it = base.find(key); it != base.end()) {
        merge_value(*it, base_map, value, child);
      } else {
        base_map.erase_below(child);  // nothing should be there; keep the map exact anyway
        base[key] = value;
      }
    }
    return;
  }
  base_map.erase_below(pointer);
  base = overlay;
}

}  // namespace

void merge_into(Document& base, const Document& overlay) {
  merge_value(base.json, base.map, overlay.json, "");
  // Every pointer the overlay has a location for exists in the merged
  // document, so its entries can be copied wholesale: replaced subtrees get
  // the overlay's locations and merged objects are attributed to the overlay.
  base.map.merge(overlay.map);
}

// ---------------------------------------------------------------------------
// Command-line overrides

void apply_override(Document& doc, const std::string& assignment) {
  const std::string origin = "--set " + assignment;
  const auto equals = assignment.find('=');
  if (equals == std::string::npos || equals == 0) throw ConfigError(origin + ": expected key=value");
  const std::string key = assignment.substr(0, equals);
  const std::string value_text = assignment.substr(equals + 1);

  std::vector<std::string> segments;
  {
    std::size_t start = 0;
    for (;;) {
      const auto dot = key.find('.', start);
      segments.push_back(key.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
      if (dot == std::string::npos) break;
      start = dot + 1;
    }
  }
  for (const auto& segment : segments) {
    if (segment.empty()) throw ConfigError(origin + ": empty name in key '" + key + "'; expected key=value");
  }

  YAML::Node parsed;
  try {
    parsed = YAML::Load(value_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin + ": value does not parse: " + e.msg);
  }
  SourceMap value_map;
  const SourceLocation here{origin, 0, 0};

  // Work on a copy so that a failure leaves the document as it was.
  Document work = doc;
  if (!work.json.is_object() && !work.json.is_array()) work.json = json::object();
  json* current = &work.json;
  std::string pointer;
  std::string shown;  // the key so far, as the user wrote it
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const std::string& segment = segments[i];
    const bool last = i + 1 == segments.size();
    const std::string parent_shown = shown.empty() ? std::string("(document)") : shown;
    shown += (shown.empty() ? "" : ".") + segment;

    if (current->is_null()) *current = json::object();
    if (current->is_array()) {
      if (!all_digits(segment)) {
        throw ConfigError(origin + ": '" + parent_shown + "' is a list; expected an index, not '" + segment + "'");
      }
      std::size_t index = 0;
      auto [end, ec] = std::from_chars(segment.data(), segment.data() + segment.size(), index);
      if (ec != std::errc() || index >= current->size()) {
        throw ConfigError(origin + ": index " + segment + " is past the end of '" + parent_shown + "' (" +
                          std::to_string(current->size()) + " items)");
      }
      pointer = child_pointer(pointer, std::to_string(index));
      current = &(*current)[index];
    } else if (current->is_object()) {
      pointer = child_pointer(pointer, segment);
      if (!current->contains(segment)) {
        (*current)[segment] = last ? json(nullptr) : json::object();
        work.map.set(pointer, here);
      }
      current = &(*current)[segment];
    } else {
      throw ConfigError(origin + ": '" + parent_shown + "' is " + std::string(current->type_name()) +
                        ", not a map or list, so it has no '" + segment + "'");
    }
  }

  YamlConverter converter(origin, value_map, false);
  json value = converter.convert(parsed, pointer);
  work.map.erase_below(pointer);
  work.map.set(pointer, here);
  work.map.merge(value_map);
  *current = std::move(value);
  doc = std::move(work);
}

// ---------------------------------------------------------------------------
// Messages

std::string pointer_to_key(const std::string& pointer) {
  if (pointer.empty()) return "(document)";
  std::string out;
  for (const auto& segment : pointer_segments(pointer)) {
    if (all_digits(segment)) {
      out += "[" + segment + "]";
    } else {
      if (!out.empty()) out += ".";
      out += segment;
    }
  }
  return out;
}

std::string locate(const SourceMap& map, const std::string& pointer, const std::string& message) {
  const std::string key = pointer_to_key(pointer);
  if (const auto where = map.find(pointer)) return prefix_of(*where) + ": " + key + ": " + message;
  return key + ": " + message;
}

}  // namespace arcmas
