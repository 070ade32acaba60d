/**
 * @file prompt_template.hpp
 * @brief Prompt templates: text files that name a plugin's values by
 *        placeholder, compiled once and rendered cheaply at every call.
 *
 * A plugin that writes prompts (the llm operator, later a supervisor or a
 * monolithic controller) declares the placeholders it offers, a name and a
 * kind each, in a PromptFields. The host hands it the templates the
 * architecture declares (its top-level `prompts:` map) in the create()
 * context; the plugin compiles the ones its parameters name against its
 * fields, and renders them with a PromptValues at every call.
 *
 * Template syntax:
 *  - `{{name}}` the value in its own format: the spec the plugin gave its
 *    slot with PromptValues::format() (e.g. the plant's format for a
 *    signal, ".1f"), else as {fmt}'s `{}` would format it;
 *  - `{{name:SPEC}}` the value formatted with the {fmt} format spec SPEC,
 *    e.g. `{{v:+.3f}}`, `{{name:>8}}`;
 *  - `{{#name}}...{{/name}}` the enclosed text only when the flag is true
 *    (or the text is not empty); `{{^name}}...{{/name}}` only when it is
 *    false (or empty). Sections nest. A line that holds nothing but a
 *    section tag (and blanks) is dropped whole, newline included.
 *  - Anything else is copied as it is, single braces included (JSON in a
 *    prompt needs no escaping); `{{` always opens a placeholder.
 *  - One newline at the very end of the text is not part of the template,
 *    so an editor that ends every file with one does not change the prompt.
 *
 * Compiling rejects an unknown name, a malformed tag, a format spec that
 * does not suit the placeholder's kind, a section on a number and an
 * unbalanced section, with a TemplateError whose what() reads
 * "file:line:column: message" (line and column 1-based, columns in UTF-8
 * characters).
 *
 * This header uses {fmt}: a plugin that includes it links fmt::fmt.
 */
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <iterator>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "arcmas/context.hpp"
#include "arcmas/params.hpp"
#include "arcmas/toolkit/dumped_json.hpp"
#include "arcmas/toolkit/value_format.hpp"

namespace arcmas::sdk {

/** A problem in a template, located: what() is "file:line:column: message". */
class TemplateError : public std::runtime_error {
 public:
  TemplateError(std::string file, int line, int column, std::string message)
      : std::runtime_error(file + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " +
                           message),
        file_(std::move(file)),
        line_(line),
        column_(column),
        message_(std::move(message)) {}
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  int column() const { return column_; }
  /** The message without its location. */
  const std::string& message() const { return message_; }

 private:
  std::string file_;
  int line_;
  int column_;
  std::string message_;
};

/** The placeholders a plugin offers: a name and a kind each. A field's slot
 *  is its position in declaration order. */
class PromptFields {
 public:
  enum class Kind { number,
                    integer,
                    text,
                    flag };
  struct Field {
    std::string name;
    Kind kind;
  };

  PromptFields() = default;
  PromptFields(std::initializer_list<Field> fields) {
    for (const auto& f : fields) add(f.name, f.kind);
  }

  /** Declare a field and return its slot; a name that is not an identifier
   *  or is declared twice is a programming error (std::logic_error). */
  std::size_t add(const std::string& name, Kind kind) {
    if (!is_identifier(name)) throw std::logic_error("prompt field '" + name + "' is not an identifier");
    if (find(name)) throw std::logic_error("prompt field '" + name + "' is declared twice");
    fields_.push_back({name, kind});
    return fields_.size() - 1;
  }

  std::size_t size() const { return fields_.size(); }
  const Field& operator[](std::size_t slot) const { return fields_.at(slot); }
  std::optional<std::size_t> find(std::string_view name) const {
    for (std::size_t i = 0; i < fields_.size(); ++i)
      if (fields_[i].name == name) return i;
    return std::nullopt;
  }
  /** The names, sorted and joined with ", " (for messages). */
  std::string names() const {
    std::vector<std::string> sorted;
    for (const auto& f : fields_) sorted.push_back(f.name);
    std::sort(sorted.begin(), sorted.end());
    std::string out;
    for (const auto& n : sorted) out += (out.empty() ? "" : ", ") + n;
    return out;
  }

  static bool is_identifier(std::string_view s) {
    if (s.empty()) return false;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const char c = s[i];
      const bool alpha = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
      if (!alpha && !(i > 0 && c >= '0' && c <= '9')) return false;
    }
    return true;
  }
  static const char* kind_name(Kind k) {
    switch (k) {
      case Kind::number: return "number";
      case Kind::integer: return "integer";
      case Kind::text: return "text";
      case Kind::flag: return "flag";
    }
    return "value";
  }

 private:
  std::vector<Field> fields_;
};

/** One set of values for a PromptFields, set by slot. A value not set
 *  renders as nothing (a section on it as false) and is null in to_json(). */
class PromptValues {
 public:
  explicit PromptValues(const PromptFields& fields) : fields_(&fields), values_(fields.size()) {}

  void number(std::size_t slot, double v) { at(slot, PromptFields::Kind::number).number = v; }
  void integer(std::size_t slot, std::int64_t v) { at(slot, PromptFields::Kind::integer).integer = v; }
  void text(std::size_t slot, std::string v) { at(slot, PromptFields::Kind::text).text = std::move(v); }
  void flag(std::size_t slot, bool v) { at(slot, PromptFields::Kind::flag).flag = v; }
  /** The {fmt} spec (without braces, e.g. ".1f") a `{{name}}` without one
   *  prints the value in @p slot with; a template's own spec wins. A spec
   *  that does not suit the slot's kind is std::invalid_argument. */
  void format(std::size_t slot, const std::string& spec) {
    const std::string f = "{:" + spec + "}";
    auto& v = values_.at(slot);
    try {
      switch ((*fields_)[slot].kind) {
        case PromptFields::Kind::number: (void)fmt::format(fmt::runtime(f), 0.0); break;
        case PromptFields::Kind::integer: (void)fmt::format(fmt::runtime(f), std::int64_t{0}); break;
        case PromptFields::Kind::text: (void)fmt::format(fmt::runtime(f), std::string()); break;
        case PromptFields::Kind::flag: (void)fmt::format(fmt::runtime(f), false); break;
      }
    } catch (const fmt::format_error& e) {
      throw std::invalid_argument("format '" + spec + "' does not suit the " +
                                  PromptFields::kind_name((*fields_)[slot].kind) + " '" + (*fields_)[slot].name +
                                  "': " + e.what());
    }
    v.format = ValueFormat(f);
  }

  const PromptFields& fields() const { return *fields_; }
  bool is_set(std::size_t slot) const { return values_.at(slot).set; }

  /** {name: value} for every field (null where unset): the same values as
   *  structured data, for whoever must not read them out of the text. */
  nlohmann::json to_json() const {
    nlohmann::json out = nlohmann::json::object();
    for (std::size_t i = 0; i < values_.size(); ++i) {
      const auto& v = values_[i];
      const auto& f = (*fields_)[i];
      if (!v.set) {
        out[f.name] = nullptr;
        continue;
      }
      switch (f.kind) {
        case PromptFields::Kind::number: out[f.name] = v.number; break;
        case PromptFields::Kind::integer: out[f.name] = v.integer; break;
        case PromptFields::Kind::text: out[f.name] = v.text; break;
        case PromptFields::Kind::flag: out[f.name] = v.flag; break;
      }
    }
    return out;
  }

  /** Append to_json().dump() to @p out, written directly: the same bytes
   *  without building the object (a request carries it at every poll).
   *  The slots in @p omit are left out, as if erased from the object. */
  void append_json(std::string& out, const std::vector<std::size_t>& omit = {}) const {
    if (order_.size() != values_.size()) {
      order_.resize(values_.size());
      for (std::size_t i = 0; i < order_.size(); ++i) order_[i] = i;
      // The object's order: by name, as nlohmann::json's map sorts its keys.
      std::sort(order_.begin(), order_.end(),
                [&](std::size_t a, std::size_t b) { return (*fields_)[a].name < (*fields_)[b].name; });
      for (std::size_t i = 1; i < order_.size(); ++i)
        if ((*fields_)[order_[i]].name == (*fields_)[order_[i - 1]].name) unique_names_ = false;
      quoted_names_.clear();
      for (std::size_t i : order_) quoted_names_.push_back(quoted_json((*fields_)[i].name));
    }
    if (!unique_names_) {  // the object keeps one value per name: let it say which
      nlohmann::json object = to_json();
      for (std::size_t slot : omit) object.erase((*fields_)[slot].name);
      out += object.dump();
      return;
    }
    out += '{';
    bool first = true;
    for (std::size_t k = 0; k < order_.size(); ++k) {
      const std::size_t i = order_[k];
      if (std::find(omit.begin(), omit.end(), i) != omit.end()) continue;
      const auto& v = values_[i];
      const auto& f = (*fields_)[i];
      if (!first) out += ',';
      first = false;
      out += quoted_names_[k];
      out += ':';
      if (!v.set) {
        out += "null";
        continue;
      }
      switch (f.kind) {
        case PromptFields::Kind::number: append_dumped_number(out, v.number); break;
        case PromptFields::Kind::integer: kPlain.append(out, v.integer); break;
        case PromptFields::Kind::text: append_quoted_json(out, v.text); break;
        case PromptFields::Kind::flag: out += v.flag ? "true" : "false"; break;
      }
    }
    out += '}';
  }

  /** Append the value in @p slot formatted with @p given, or with the
   *  slot's own format when @p given is null. */
  void format_into(std::string& out, std::size_t slot, const ValueFormat* given) const {
    const auto& v = values_.at(slot);
    if (!v.set) return;
    const ValueFormat& format = given ? *given : v.format;
    switch ((*fields_)[slot].kind) {
      case PromptFields::Kind::number: format.append(out, v.number); break;
      case PromptFields::Kind::integer: format.append(out, v.integer); break;
      case PromptFields::Kind::text: format.append(out, v.text); break;
      case PromptFields::Kind::flag: format.append(out, v.flag); break;
    }
  }
  /** Whether a section on @p slot is open: a true flag or a non-empty text. */
  bool truthy(std::size_t slot) const {
    const auto& v = values_.at(slot);
    if (!v.set) return false;
    return (*fields_)[slot].kind == PromptFields::Kind::flag ? v.flag : !v.text.empty();
  }

 private:
  struct Value {
    bool set{false};
    double number{0.0};
    std::int64_t integer{0};
    std::string text;
    bool flag{false};
    ValueFormat format;  // "{:SPEC}" for a placeholder without a spec, else "{}"
  };
  inline static const ValueFormat kPlain{};
  mutable std::vector<std::size_t> order_;  // slots by name, for append_json
  mutable std::vector<std::string> quoted_names_;  // their names, quoted, in that order
  mutable bool unique_names_{true};
  Value& at(std::size_t slot, PromptFields::Kind kind) {
    if ((*fields_)[slot].kind != kind)
      throw std::logic_error("prompt field '" + (*fields_)[slot].name + "' is a " +
                             PromptFields::kind_name((*fields_)[slot].kind) + ", not a " +
                             PromptFields::kind_name(kind));
    auto& v = values_[slot];
    v.set = true;
    return v;
  }

  const PromptFields* fields_;
  std::vector<Value> values_;
};

/** A compiled template. */
class PromptTemplate {
 public:
  PromptTemplate() = default;

  /** Compile @p text against @p fields; @p file names the text in errors.
   *  Throws TemplateError. */
  PromptTemplate(std::string_view text, std::string file, const PromptFields& fields)
      : file_(std::move(file)), fields_(fields.size()) {
    Compiler(*this, text, fields).run();
  }

  const std::string& file() const { return file_; }
  /** Whether the template names the field in @p slot anywhere. */
  bool uses(std::size_t slot) const {
    return std::any_of(nodes_.begin(), nodes_.end(),
                       [&](const Node& n) { return n.op != Node::literal && n.slot == slot; });
  }

  /** Render with @p values (of the same PromptFields the template was compiled against). */
  std::string render(const PromptValues& values) const {
    std::string out;
    render_into(out, values);
    return out;
  }
  void render_into(std::string& out, const PromptValues& values) const {
    if (values.fields().size() != fields_)
      throw std::logic_error("prompt template '" + file_ + "' rendered with values of other fields");
    for (std::size_t i = 0; i < nodes_.size(); ++i) {
      const Node& n = nodes_[i];
      switch (n.op) {
        case Node::literal: out += n.text; break;
        case Node::value: values.format_into(out, n.slot, n.has_format ? &n.format : nullptr); break;
        case Node::section:
        case Node::inverted:
          if (values.truthy(n.slot) == (n.op == Node::inverted)) i = n.end;  // skip to the closing node
          break;
        case Node::close: break;
      }
    }
  }

 private:
  struct Node {
    enum Op { literal,
              value,
              section,
              inverted,
              close } op{literal};
    std::size_t slot{0};
    std::string text;    // literal: the text
    std::size_t end{0};  // section, inverted: index of the closing node
    bool has_format{false};  // value: its own format string, else the value's
    ValueFormat format;      // value: that string
  };

  class Compiler {
   public:
    Compiler(PromptTemplate& t, std::string_view text, const PromptFields& fields)
        : t_(t), text_(text), fields_(fields) {
      if (!text_.empty() && text_.back() == '\n') {
        text_.remove_suffix(1);
        if (!text_.empty() && text_.back() == '\r') text_.remove_suffix(1);
      }
    }

    void run() {
      std::size_t pos = 0;
      std::string literal;
      struct Open {
        std::size_t node;
        std::size_t at;
      };
      std::vector<Open> open;
      while (pos < text_.size()) {
        const std::size_t tag = text_.find("{{", pos);
        if (tag == std::string_view::npos) {
          literal.append(text_.substr(pos));
          break;
        }
        const std::size_t close = text_.find("}}", tag + 2);
        if (close == std::string_view::npos) fail(tag, "'{{' without a closing '}}'");
        std::string_view body = trim(text_.substr(tag + 2, close - tag - 2));
        std::size_t next = close + 2;
        const char sigil = body.empty() ? '\0' : body.front();
        const bool is_section = sigil == '#' || sigil == '^' || sigil == '/';
        if (is_section) body = trim(body.substr(1));

        std::string_view name = body, spec;
        bool has_spec = false;
        if (!is_section) {
          if (const auto colon = body.find(':'); colon != std::string_view::npos) {
            name = trim(body.substr(0, colon));
            spec = body.substr(colon + 1);
            has_spec = true;
          }
        }
        if (!PromptFields::is_identifier(name) || body.find('{') != std::string_view::npos ||
            body.find('}') != std::string_view::npos)
          fail(tag, "malformed placeholder '" + std::string(text_.substr(tag, next - tag)) +
                        "'; expected {{name}}, {{name:format}}, {{#name}}, {{^name}} or {{/name}}");
        const auto slot = fields_.find(name);
        if (!slot)
          fail(tag, "unknown placeholder '" + std::string(name) + "'; expected one of " + fields_.names());
        const auto kind = fields_[*slot].kind;

        std::string before = std::string(text_.substr(pos, tag - pos));
        if (is_section) {
          // A line that holds only this tag disappears, newline and all.
          const std::size_t line_start = text_.rfind('\n', tag == 0 ? 0 : tag - 1);
          const std::size_t from = line_start == std::string_view::npos || tag == 0 ? 0 : line_start + 1;
          std::size_t after = next;
          while (after < text_.size() && (text_[after] == ' ' || text_[after] == '\t')) ++after;
          const bool blank_before = from >= pos && only_blanks(text_.substr(from, tag - from));
          bool ends_line = after == text_.size() || text_[after] == '\n' ||
                           (text_[after] == '\r' && after + 1 < text_.size() && text_[after + 1] == '\n');
          if (blank_before && ends_line) {
            before.resize(before.size() - (tag - from));
            next = after == text_.size() ? after : after + (text_[after] == '\r' ? 2 : 1);
          }
        }
        literal += before;
        flush(literal);

        if (sigil == '/') {
          if (open.empty()) fail(tag, "'{{/" + std::string(name) + "}}' closes no section");
          const Node& opened = t_.nodes_[open.back().node];
          if (opened.slot != *slot)
            fail(tag, "'{{/" + std::string(name) + "}}' does not close the open section '{{" +
                          (opened.op == Node::section ? "#" : "^") + fields_[opened.slot].name + "}}' (" +
                          where(open.back().at) + ")");
          t_.nodes_[open.back().node].end = t_.nodes_.size();
          t_.nodes_.push_back({Node::close, *slot, {}, 0, false, {}});
          open.pop_back();
        } else if (is_section) {
          if (kind != PromptFields::Kind::flag && kind != PromptFields::Kind::text)
            fail(tag, "'" + std::string(name) + "' is a " + PromptFields::kind_name(kind) +
                          "; a section needs a flag or a text");
          open.push_back({t_.nodes_.size(), tag});
          t_.nodes_.push_back({sigil == '#' ? Node::section : Node::inverted, *slot, {}, 0, false, {}});
        } else {
          std::string format = has_spec ? "{:" + std::string(spec) + "}" : "{}";
          check_format(tag, std::string(name), kind, format, std::string(spec));
          t_.nodes_.push_back({Node::value, *slot, {}, 0, has_spec, ValueFormat(std::move(format))});
        }
        pos = next;
      }
      if (!open.empty()) {
        const Node& n = t_.nodes_[open.back().node];
        fail(open.back().at, "section '{{" + std::string(n.op == Node::section ? "#" : "^") +
                                 fields_[n.slot].name + "}}' is never closed");
      }
      flush(literal);
    }

   private:
    static std::string_view trim(std::string_view s) {
      while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
      while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
      return s;
    }
    static bool only_blanks(std::string_view s) {
      return std::all_of(s.begin(), s.end(), [](char c) { return c == ' ' || c == '\t'; });
    }

    void flush(std::string& literal) {
      if (literal.empty()) return;
      t_.nodes_.push_back({Node::literal, 0, std::move(literal), 0, false, {}});
      literal.clear();
    }

    void check_format(std::size_t at, const std::string& name, PromptFields::Kind kind,
                      const std::string& format, const std::string& spec) const {
      try {
        switch (kind) {
          case PromptFields::Kind::number: (void)fmt::format(fmt::runtime(format), 0.0); break;
          case PromptFields::Kind::integer: (void)fmt::format(fmt::runtime(format), std::int64_t{0}); break;
          case PromptFields::Kind::text: (void)fmt::format(fmt::runtime(format), std::string()); break;
          case PromptFields::Kind::flag: (void)fmt::format(fmt::runtime(format), false); break;
        }
      } catch (const fmt::format_error& e) {
        fail(at, "format ':" + spec + "' does not suit the " + PromptFields::kind_name(kind) + " '" + name +
                     "': " + e.what());
      }
    }

    /** 1-based line and column (in UTF-8 characters) of byte @p at. */
    std::pair<int, int> position(std::size_t at) const {
      int line = 1, column = 1;
      for (std::size_t i = 0; i < at && i < text_.size(); ++i) {
        const auto c = static_cast<unsigned char>(text_[i]);
        if (c == '\n') {
          ++line;
          column = 1;
        } else if ((c & 0xC0) != 0x80) {
          ++column;
        }
      }
      return {line, column};
    }
    std::string where(std::size_t at) const {
      const auto [line, column] = position(at);
      return "line " + std::to_string(line) + ", column " + std::to_string(column);
    }
    [[noreturn]] void fail(std::size_t at, const std::string& message) const {
      const auto [line, column] = position(at);
      throw TemplateError(t_.file_, line, column, message);
    }

    PromptTemplate& t_;
    std::string_view text_;
    const PromptFields& fields_;
  };

  std::string file_;
  std::size_t fields_{0};
  std::vector<Node> nodes_;
};

/** A template as the host hands it over in the create() context. */
struct PromptSource {
  std::string name;
  std::string file;  ///< the path the host read it from, for messages
  std::string text;
};

/** The template the architecture declared as @p name, if the host passed
 *  it: the create() context carries {"prompts": {name: {"file", "text"}}}. */
inline std::optional<PromptSource> prompt_source(const Context& context, const std::string& name) {
  const auto& raw = context.raw();
  if (!raw.contains("prompts") || !raw.at("prompts").is_object()) return std::nullopt;
  const auto& all = raw.at("prompts");
  if (!all.contains(name) || !all.at(name).is_object()) return std::nullopt;
  const auto& p = all.at(name);
  PromptSource s;
  s.name = name;
  s.file = p.value("file", name);
  s.text = p.value("text", std::string{});
  return s;
}

/** The names of the templates the host passed, sorted, joined with ", ". */
inline std::string prompt_names(const Context& context) {
  const auto& raw = context.raw();
  std::string out;
  if (raw.contains("prompts") && raw.at("prompts").is_object())
    for (const auto& [name, _] : raw.at("prompts").items()) out += (out.empty() ? "" : ", ") + name;
  return out;
}

/** Compile the template whose name is the string parameter @p key of
 *  @p params, against @p fields. ParamError on @p key when the parameter is
 *  missing, when the architecture declares no template of that name, or
 *  when the template does not compile (the message then starts with the
 *  template's file:line:column). */
inline PromptTemplate prompt_template(const Params& params, const std::string& key, const Context& context,
                                      const PromptFields& fields) {
  const std::string name = params.string(key);
  const auto source = prompt_source(context, name);
  if (!source) {
    const std::string known = prompt_names(context);
    throw ParamError(params.path(key), "no prompt template named '" + name + "'; the architecture's prompts " +
                                           (known.empty() ? std::string("declare none") : "declare " + known));
  }
  try {
    return PromptTemplate(source->text, source->file, fields);
  } catch (const TemplateError& e) {
    throw ParamError(params.path(key), e.what());
  }
}

}  // namespace arcmas::sdk
