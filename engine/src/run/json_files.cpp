#include "run/json_files.hpp"

#include <unistd.h>

#include <fstream>

#include <fmt/format.h>

#include "arcmas/toolkit/bounded_json.hpp"
#include "base/errors.hpp"
#include "config/document.hpp"
#include "config/json_input.hpp"
#include "config/schema_dir.hpp"

namespace arcmas {

nlohmann::json read_json_or_null(const std::filesystem::path& p) {
  try {
    return sdk::parse_bounded_json(read_text_file(p));
  } catch (const std::exception&) {
    return nullptr;  // missing, unreadable, malformed or past a bound
  }
}

nlohmann::json read_checked_json(const std::filesystem::path& file, const std::string& schema_name) {
  const std::string name = file.string();
  const std::string text = read_text_file(file);
  Document doc;
  doc.json = parse_json_input(text, name);  // located: not JSON, or past a bound
  if (!doc.json.is_object())
    throw ConfigError(fmt::format("{}:1:1: expected a JSON object, got {}", name, doc.json.type_name()));
  doc.map.set("", SourceLocation{name, 0, 0});  // every message names the file and the member
  validate_against(doc, load_schema_file(schema_dir() / schema_name));
  return std::move(doc.json);
}

nlohmann::json read_manifest(const std::filesystem::path& file) {
  return read_checked_json(file, "manifest.schema.json");
}

nlohmann::json read_manifest_if_any(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) return nullptr;
  return read_manifest(file);
}

nlohmann::json read_campaign_plan(const std::filesystem::path& file) {
  return read_checked_json(file, "campaign_plan.schema.json");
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
  out.close();
  if (!out) throw RunError(fmt::format("{}: cannot write", p.string()));
}

void write_text_atomically(const std::filesystem::path& p, const std::string& text) {
  const std::filesystem::path tmp = p.string() + fmt::format(".tmp{}", static_cast<long>(getpid()));
  std::error_code ec;
  try {
    write_text(tmp, text);
  } catch (const RunError&) {
    std::filesystem::remove(tmp, ec);  // a full disk leaves no empty temporary behind
    throw RunError(fmt::format("{}: cannot write", p.string()));
  }
  std::filesystem::rename(tmp, p, ec);
  if (ec) {
    const std::string why = ec.message();
    std::filesystem::remove(tmp, ec);
    throw RunError(fmt::format("{}: cannot write: {}", p.string(), why));
  }
}

}  // namespace arcmas
