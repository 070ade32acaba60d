// YAML loading, merging, command-line overrides and error location for
// configuration documents. Schema validation lives in schema_validation.cpp.
#include "config/document.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <optional>
#include <string_view>
#include <set>
#include <sstream>
#include <system_error>
#include <vector>

#include <fmt/format.h>
#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>
#include <yaml-cpp/yaml.h>

#include "base/errors.hpp"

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

// The core schema's forms, matched by hand: std::regex recurses once per
// character and overflows the stack on a scalar of some 30 000 digits.
bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_hex_digit(char c) { return is_digit(c) || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F'); }

/** [-+]?[0-9]+ */
bool matches_decimal_int(std::string_view s) {
  if (!s.empty() && (s[0] == '-' || s[0] == '+')) s.remove_prefix(1);
  return !s.empty() && std::all_of(s.begin(), s.end(), is_digit);
}

/** 0x[0-9a-fA-F]+ or 0o[0-7]+ */
bool matches_prefixed_int(std::string_view s) {
  if (s.size() < 3 || s[0] != '0' || (s[1] != 'x' && s[1] != 'o')) return false;
  const bool hex = s[1] == 'x';
  return std::all_of(s.begin() + 2, s.end(), [hex](char c) { return hex ? is_hex_digit(c) : (c >= '0' && c <= '7'); });
}

/** [-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)? */
bool matches_decimal_float(std::string_view s) {
  std::size_t i = 0;
  const auto digits = [&] {
    const std::size_t from = i;
    while (i < s.size() && is_digit(s[i])) ++i;
    return i - from;
  };
  if (i < s.size() && (s[i] == '-' || s[i] == '+')) ++i;
  if (i < s.size() && s[i] == '.') {
    ++i;
    if (digits() == 0) return false;
  } else {
    if (digits() == 0) return false;
    if (i < s.size() && s[i] == '.') {
      ++i;
      digits();
    }
  }
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '-' || s[i] == '+')) ++i;
    if (digits() == 0) return false;
  }
  return i == s.size();
}

bool matches_one_of(std::string_view s, std::initializer_list<std::string_view> forms) {
  return std::find(forms.begin(), forms.end(), s) != forms.end();
}

/** The offset of the first byte that is not part of well-formed UTF-8, or
 *  npos. Every name ends up in JSON output, which must be UTF-8. */
std::size_t invalid_utf8_at(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t extra = 0;
    unsigned char low = 0x80, high = 0xBF;  // the allowed range of the second byte
    if (c < 0x80) {
      ++i;
      continue;
    } else if (c >= 0xC2 && c <= 0xDF) {
      extra = 1;
    } else if (c >= 0xE0 && c <= 0xEF) {
      extra = 2;
      if (c == 0xE0) low = 0xA0;   // no overlong forms
      if (c == 0xED) high = 0x9F;  // no surrogates
    } else if (c >= 0xF0 && c <= 0xF4) {
      extra = 3;
      if (c == 0xF0) low = 0x90;
      if (c == 0xF4) high = 0x8F;  // nothing above U+10FFFF
    } else {
      return i;
    }
    if (i + extra >= s.size()) return i;
    for (std::size_t k = 1; k <= extra; ++k) {
      const auto b = static_cast<unsigned char>(s[i + k]);
      if (k == 1 ? (b < low || b > high) : (b < 0x80 || b > 0xBF)) return i;
    }
    i += extra + 1;
  }
  return std::string_view::npos;
}

std::string invalid_utf8_message(std::string_view s, std::size_t at, const char* what) {
  return fmt::format("{} is not valid UTF-8 (byte 0x{:02X} at offset {}); expected UTF-8 text", what,
                     static_cast<unsigned char>(s[at]), at);
}

/** Read a plain (unquoted) scalar the way the YAML 1.2 core schema does. */
json resolve_plain_scalar(const std::string& text) {
  if (text.empty() || text == "~" || text == "null" || text == "Null" || text == "NULL") return nullptr;
  if (text == "true" || text == "True" || text == "TRUE") return true;
  if (text == "false" || text == "False" || text == "FALSE") return false;

  const char* first = text.data();
  const char* last = text.data() + text.size();

  if (matches_decimal_int(text)) {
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
  if (matches_prefixed_int(text)) {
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
  if (matches_decimal_float(text)) {
    const char* start = text[0] == '+' ? first + 1 : first;
    double value = 0.0;
    auto [end, ec] = std::from_chars(start, last, value);
    // A value outside the range of a double stays a string, which the
    // schema then rejects with the text as written.
    if (ec == std::errc() && end == last) return value;
    return text;
  }
  if (matches_one_of(text, {".inf", ".Inf", ".INF", "+.inf", "+.Inf", "+.INF", "-.inf", "-.Inf", "-.INF"})) {
    return text[0] == '-' ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
  }
  if (matches_one_of(text, {".nan", ".NaN", ".NAN"})) return std::numeric_limits<double>::quiet_NaN();
  return text;
}

// The bounds on one YAML document, far above what any scenario, architecture
// or campaign holds (a few hundred values, a few KB of text). ParserWatch
// checks the values and the text before yaml-cpp builds its tree, which
// costs some hundreds of bytes per value; YamlConverter checks them again
// with every alias copied where it is used, as the JSON it builds holds it.
constexpr std::size_t kMaxYamlDepth = 256;
constexpr std::size_t kMaxYamlValues = 250'000;
constexpr std::size_t kMaxYamlTextBytes = 16U << 20;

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
    if (open_.size() > kMaxDepth)
      fail(node.Mark(), pointer, fmt::format("nesting is deeper than {} levels; expected a flatter document", kMaxDepth));
    // Aliases are shared in yaml-cpp's tree but copied here, so a few
    // hundred bytes of nested aliases could expand to gigabytes.
    if (++nodes_ > kMaxNodes)
      fail(node.Mark(), pointer,
           fmt::format("the document expands to more than {} values (aliases are copied where they are used); "
                       "expected a smaller document",
                       kMaxNodes));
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
  static constexpr std::size_t kMaxDepth = kMaxYamlDepth;
  static constexpr std::size_t kMaxNodes = kMaxYamlValues;
  static constexpr std::size_t kMaxBytes = kMaxYamlTextBytes;

  void count_bytes(const YAML::Mark& mark, const std::string& pointer, std::size_t n) {
    bytes_ += n;
    if (bytes_ > kMaxBytes)
      fail(mark, pointer,
           fmt::format("the document expands to more than {} MiB of text (aliases are copied where they are used); "
                       "expected a smaller document",
                       kMaxBytes >> 20));
  }

  json convert_node(const YAML::Node& node, const std::string& pointer) {
    switch (node.Type()) {
      case YAML::NodeType::Undefined:
      case YAML::NodeType::Null:
        return nullptr;
      case YAML::NodeType::Scalar: {
        const std::string& text = node.Scalar();
        count_bytes(node.Mark(), pointer, text.size());
        if (const auto at = invalid_utf8_at(text); at != std::string_view::npos)
          fail(node.Mark(), pointer, invalid_utf8_message(text, at, "the value"));
        return scalar(node);
      }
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
          count_bytes(key.Mark(), pointer, name.size());
          // Reported at the map that holds it: the key itself cannot be shown.
          if (const auto at = invalid_utf8_at(name); at != std::string_view::npos)
            fail(key.Mark(), pointer, invalid_utf8_message(name, at, "a key"));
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
  std::size_t nodes_{0};
  std::size_t bytes_{0};
};

/** Watches the parser's events before any node is built. yaml-cpp 0.7
 *  does not always terminate on malformed input: a text that starts with
 *  ',' gives empty documents without end, each one allocated, until memory
 *  runs out. A second document is an error here anyway, so the watch
 *  stops at its start; and no text gives more events than a few per
 *  byte. It also refuses a document of more values (map keys aside) or
 *  more scalar text than YamlConverter accepts, before yaml-cpp's tree of
 *  it is built: a flow list of 60 MB would take gigabytes there. An alias
 *  counts once here, so nothing the converter accepts is refused. */
class ParserWatch : public YAML::EventHandler {
 public:
  ParserWatch(std::string name, std::size_t max_events) : name_(std::move(name)), max_events_(max_events) {}

  void OnDocumentStart(const YAML::Mark& mark) override {
    if (documents_++ == 0) {
      first_ = mark;
      return;
    }
    if (mark.pos == first_.pos) stuck(mark);
    second_ = mark;  // reported at its first node, where the old reading put it
  }
  void OnDocumentEnd() override {
    if (second_) another(*second_);
  }
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { count(mark); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override { count(mark); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t, const std::string& value) override {
    count(mark);
    text_bytes_ += value.size();
    if (text_bytes_ > kMaxYamlTextBytes)
      too_large(mark, fmt::format("more than {} MiB of text", kMaxYamlTextBytes >> 20));
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {
    count(mark);
    open_.push_back({false, false});
  }
  void OnSequenceEnd() override { open_.pop_back(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    count(mark);
    open_.push_back({true, true});
  }
  void OnMapEnd() override { open_.pop_back(); }

 private:
  struct Open {
    bool map;
    bool key_next;  // in a map, nodes alternate: key, value, key, ...
  };

  void count(const YAML::Mark& mark) {
    if (second_) another(mark);
    if (++events_ > max_events_) stuck(mark);
    bool key = false;
    if (!open_.empty() && open_.back().map) {
      key = open_.back().key_next;
      open_.back().key_next = !key;
    }
    if (!key && ++values_ > kMaxYamlValues) too_large(mark, fmt::format("more than {} values", kMaxYamlValues));
  }
  [[noreturn]] void too_large(const YAML::Mark& mark, const std::string& what) const {
    throw ConfigError(prefix_of(location_of(name_, mark, true)) + ": the document holds " + what +
                      " by here; expected a smaller document (a scenario holds a few hundred values)");
  }
  [[noreturn]] void stuck(const YAML::Mark& mark) const {
    throw ConfigError(prefix_of(location_of(name_, mark, true)) +
                      ": the YAML parser makes no progress from here; expected valid YAML");
  }
  [[noreturn]] void another(const YAML::Mark& mark) const {
    throw ConfigError(prefix_of(location_of(name_, mark, true)) +
                      ": expected a single YAML document, found another one here");
  }

  std::string name_;
  std::size_t max_events_;
  std::size_t events_{0};
  std::size_t values_{0};
  std::size_t text_bytes_{0};
  std::vector<Open> open_;
  std::size_t documents_{0};
  YAML::Mark first_;
  std::optional<YAML::Mark> second_;
};

/** Parse @p text as one YAML document (an empty text gives a null node). */
YAML::Node parse_single_document(const std::string& text, const std::string& name) {
  try {
    std::istringstream in(text);
    YAML::Parser parser(in);
    ParserWatch watch(name, 4 * text.size() + 64);
    while (parser.HandleNextDocument(watch)) {
    }
  } catch (const YAML::Exception&) {
    // Reported below, by the parse that builds the nodes.
  }
  std::vector<YAML::Node> documents;
  try {
    documents = YAML::LoadAll(text);
  } catch (const YAML::DeepRecursion& e) {
    // yaml-cpp's own words for this are "bad file".
    throw ConfigError(prefix_of(location_of(name, e.mark, true)) +
                      ": nesting is too deep for the YAML parser; expected a flatter document");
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

std::string utf8_or_replaced(std::string_view text) {
  std::string out;
  while (!text.empty()) {
    const std::size_t at = invalid_utf8_at(text);
    if (at == std::string_view::npos) break;
    out.append(text.substr(0, at));
    out.append("\xEF\xBF\xBD");  // U+FFFD
    text.remove_prefix(at + 1);
  }
  out.append(text);
  return out;
}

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
  // Read in pieces up to a bound, so that a device that never ends (such
  // as /dev/zero) or a huge file given by mistake is refused instead of
  // being read until memory runs out.
  std::string text;
  std::vector<char> piece(1 << 16);
  while (in.read(piece.data(), static_cast<std::streamsize>(piece.size())) || in.gcount() > 0) {
    text.append(piece.data(), static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxTextFileBytes)
      throw ConfigError(fmt::format(
          "{}: more than {} MiB; expected a text file such as a scenario, an architecture "
          "or a manifest",
          name, kMaxTextFileBytes >> 20));
  }
  if (in.bad()) throw ConfigError(name + ": cannot read file");
  return text;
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

namespace {

/** The element of list @p list named @p name (an object whose "name" is
 *  it): its index. ConfigError listing the names there are otherwise. */
std::size_t named_element(const json& list, const std::string& name, const std::string& origin,
                          const std::string& list_shown) {
  std::vector<std::string> names;
  std::optional<std::size_t> found;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const json& e = list[i];
    if (!e.is_object() || !e.contains("name") || !e.at("name").is_string()) continue;
    names.push_back(e.at("name").get<std::string>());
    if (names.back() == name && !found) found = i;
  }
  if (found) return *found;
  if (names.empty())
    throw ConfigError(origin + ": '" + list_shown + "' is a list whose items have no names; expected an index, not '" +
                      name + "'");
  std::string listed;
  for (const auto& n : names) listed += (listed.empty() ? "" : ", ") + n;
  throw ConfigError(origin + ": '" + list_shown + "' has no item named '" + name + "'; expected an index or one of " +
                    listed);
}

/** @p segments with every list item named by its name, and every "*",
 *  resolved against @p root: one list of segments per place the key
 *  reaches, in document order. Past a part of the path that does not exist
 *  yet the segments stay as written (apply_override creates them). */
std::vector<std::vector<std::string>> expand_key(const json& root, const std::vector<std::string>& segments,
                                                 const std::string& origin) {
  std::vector<std::vector<std::string>> out;
  struct Partial {
    const json* node;
    std::vector<std::string> done;
    std::string shown;
  };
  std::vector<Partial> todo{{&root, {}, ""}};
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const std::string& segment = segments[i];
    std::vector<Partial> next;
    for (auto& p : todo) {
      const std::string parent_shown = p.shown.empty() ? std::string("(document)") : p.shown;
      auto step = [&](const json* child, const std::string& written) {
        Partial q{child, p.done, p.shown + (p.shown.empty() ? "" : ".") + written};
        q.done.push_back(written);
        next.push_back(std::move(q));
      };
      if (p.node == nullptr) {  // below what exists: as written
        step(nullptr, segment);
      } else if (p.node->is_array() && segment == "*") {
        if (p.node->empty()) throw ConfigError(origin + ": '" + parent_shown + "' is an empty list; '*' matches nothing");
        for (std::size_t k = 0; k < p.node->size(); ++k) step(&(*p.node)[k], std::to_string(k));
      } else if (p.node->is_object() && segment == "*") {
        if (p.node->empty()) throw ConfigError(origin + ": '" + parent_shown + "' is an empty map; '*' matches nothing");
        for (const auto& [k, v] : p.node->items()) step(&v, k);
      } else if (p.node->is_array() && !segment.empty() && !all_digits(segment)) {
        const std::size_t k = named_element(*p.node, segment, origin, parent_shown);
        step(&(*p.node)[k], std::to_string(k));
      } else if (p.node->is_array() && all_digits(segment)) {
        std::size_t k = 0;
        auto [end, ec] = std::from_chars(segment.data(), segment.data() + segment.size(), k);
        step(ec == std::errc() && k < p.node->size() ? &(*p.node)[k] : nullptr, segment);
      } else if (p.node->is_object()) {
        const auto it = p.node->find(segment);
        step(it != p.node->end() ? &*it : nullptr, segment);
      } else {
        step(nullptr, segment);  // a scalar: apply_override says what is wrong
      }
    }
    todo = std::move(next);
  }
  for (auto& p : todo) out.push_back(std::move(p.done));
  return out;
}

}  // namespace

void apply_override(Document& doc, const std::string& assignment) {
  // A long value is shortened where it names the origin of a message; the
  // message shows what is wrong with it.
  const std::string origin =
      "--set " + (assignment.size() > 80 ? assignment.substr(0, 60) + "... (" + std::to_string(assignment.size()) +
                                               " characters)"
                                         : assignment);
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
    // The assignment itself is not shown: the terminal would get the bad bytes.
    if (const auto at = invalid_utf8_at(segment); at != std::string_view::npos)
      throw ConfigError("--set: " + invalid_utf8_message(segment, at, "the key"));
  }
  if (const auto at = invalid_utf8_at(value_text); at != std::string_view::npos)
    throw ConfigError("--set " + key + ": " + invalid_utf8_message(value_text, at, "the value"));

  YAML::Node parsed;
  try {
    parsed = YAML::Load(value_text);
  } catch (const YAML::DeepRecursion&) {
    throw ConfigError(origin + ": nesting is too deep for the YAML parser; expected a flatter value");
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin + ": value does not parse: " + e.msg);
  }
  const SourceLocation here{origin, 0, 0};

  // Work on a copy so that a failure leaves the document as it was.
  Document work = doc;
  if (!work.json.is_object() && !work.json.is_array()) work.json = json::object();
  for (const auto& place : expand_key(work.json, segments, origin)) {
    json* current = &work.json;
    std::string pointer;
    std::string shown;  // the key so far, list items by index
    for (std::size_t i = 0; i < place.size(); ++i) {
      const std::string& segment = place[i];
      const bool last = i + 1 == place.size();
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

    SourceMap value_map;
    YamlConverter converter(origin, value_map, false);
    json value = converter.convert(parsed, pointer);
    work.map.erase_below(pointer);
    work.map.set(pointer, here);
    work.map.merge(value_map);
    *current = std::move(value);
  }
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

std::filesystem::path resolve_relative(const Document& doc, const std::string& pointer, const std::string& path) {
  const std::filesystem::path p(path);
  if (p.is_absolute()) return p;
  std::filesystem::path base;
  if (const auto where = doc.map.find(pointer); where && where->file.rfind("--set ", 0) != 0)
    base = std::filesystem::path(where->file).parent_path();
  return (base / p).lexically_normal();
}

std::string locate(const SourceMap& map, const std::string& pointer, const std::string& message) {
  const std::string key = pointer_to_key(pointer);
  if (const auto where = map.find(pointer)) return prefix_of(*where) + ": " + key + ": " + message;
  return key + ": " + message;
}

}  // namespace arcmas
