#include "run/json_files.hpp"

#include <unistd.h>

#include <fstream>

#include <fmt/format.h>

#include "config/config_error.hpp"

namespace arcmas {

nlohmann::json read_json_or_null(const std::filesystem::path& p) {
  std::ifstream in(p);
  if (!in) return nullptr;
  try {
    return nlohmann::json::parse(in);
  } catch (const std::exception&) {
    return nullptr;
  }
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
