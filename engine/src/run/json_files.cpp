#include "run/json_files.hpp"

#include <unistd.h>

#include <fstream>

#include <fmt/format.h>

#include "arcmas/toolkit/bounded_json.hpp"
#include "base/errors.hpp"
#include "config/document.hpp"

namespace arcmas {

nlohmann::json read_json_or_null(const std::filesystem::path& p) {
  try {
    return sdk::parse_bounded_json(read_text_file(p));
  } catch (const std::exception&) {
    return nullptr;  // missing, unreadable, malformed or past a bound
  }
}

const nlohmann::json* checked_member(const nlohmann::json& j, const std::string& pointer, const std::string& key,
                                     bool (nlohmann::json::*is)() const noexcept, const char* expected,
                                     const std::filesystem::path& file) {
  if (!j.is_object()) return nullptr;
  const auto it = j.find(key);
  if (it == j.end() || it->is_null()) return nullptr;
  if (((*it).*is)()) return &*it;
  std::string got = it->dump();
  if (got.size() > 60) got = got.substr(0, 57) + "...";
  throw ConfigError(fmt::format("{}: {}: expected {}, got {}", file.string(),
                                pointer_to_key(child_pointer(pointer, key)), expected, got));
}

std::string string_member(const nlohmann::json& j, const std::string& pointer, const std::string& key,
                          const std::filesystem::path& file, const std::string& fallback) {
  const nlohmann::json* v = checked_member(j, pointer, key, &nlohmann::json::is_string, "a string", file);
  return v ? v->get<std::string>() : fallback;
}

void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
  out.flush();
  if (!out) throw RunError(fmt::format("{}: cannot write", p.string()));
}

void write_text_atomically(const std::filesystem::path& p, const std::string& text) {
  const std::filesystem::path tmp = p.string() + fmt::format(".tmp{}", static_cast<long>(getpid()));
  write_text(tmp, text);
  std::error_code ec;
  std::filesystem::rename(tmp, p, ec);
  if (ec) throw RunError(fmt::format("{}: cannot write: {}", p.string(), ec.message()));
}

}  // namespace arcmas
