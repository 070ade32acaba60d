#include "config/prompt_files.hpp"

#include <cstdint>

#include <fmt/format.h>

#include "base/errors.hpp"
#include "base/sha256.hpp"

namespace arcmas {

namespace {

/** The offset of the first byte that breaks UTF-8 in @p s, or npos. */
std::size_t invalid_utf8_at(const std::string& s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t n = 0;
    std::uint32_t cp = 0;
    if (c < 0x80) {
      ++i;
      continue;
    } else if ((c & 0xE0) == 0xC0) {
      n = 1;
      cp = c & 0x1F;
    } else if ((c & 0xF0) == 0xE0) {
      n = 2;
      cp = c & 0x0F;
    } else if ((c & 0xF8) == 0xF0) {
      n = 3;
      cp = c & 0x07;
    } else {
      return i;
    }
    for (std::size_t k = 1; k <= n; ++k) {
      if (i + k >= s.size()) return i;
      const auto d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xC0) != 0x80) return i;
      cp = (cp << 6) | (d & 0x3F);
    }
    const std::uint32_t min = n == 1 ? 0x80 : n == 2 ? 0x800
                                                     : 0x10000;
    if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return i;
    i += n + 1;
  }
  return std::string::npos;
}

}  // namespace

PromptFiles PromptFiles::load(const Document& doc) {
  PromptFiles out;
  if (!doc.json.contains("prompts") || !doc.json.at("prompts").is_object()) return out;
  for (const auto& [name, value] : doc.json.at("prompts").items()) {
    const std::string at = "/prompts/" + escape_pointer_segment(name);
    if (!value.is_string() || value.get<std::string>().empty())
      throw ConfigError(locate(doc.map, at, "expected the path of a template file"));
    PromptFile f;
    f.name = name;
    f.declared = value.get<std::string>();
    f.path = resolve_relative(doc, at, f.declared);
    try {
      f.text = read_text_file(f.path);
    } catch (const ConfigError& e) {
      throw ConfigError(locate(doc.map, at, std::string("prompt template ") + e.what()));
    }
    if (const auto bad = invalid_utf8_at(f.text); bad != std::string::npos)
      throw ConfigError(locate(doc.map, at,
                               fmt::format("prompt template {}: not UTF-8 text (byte {})", f.path.string(), bad)));
    f.sha256 = sha256_hex(f.text);
    out.context_[name] = {{"file", f.path.string()}, {"text", f.text}};
    out.files_.push_back(std::move(f));
  }
  return out;
}

nlohmann::json PromptFiles::manifest() const {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& f : files_) out.push_back({{"name", f.name}, {"file", f.declared}, {"sha256", f.sha256}, {"text", f.text}});
  return out;
}

}  // namespace arcmas
