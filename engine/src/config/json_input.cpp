#include "config/json_input.hpp"

#include <fmt/format.h>

#include "arcmas/toolkit/bounded_json.hpp"
#include "base/errors.hpp"
#include "config/document.hpp"

namespace arcmas {

std::string json_line_col(const std::string& text, std::size_t offset) {
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return fmt::format("{}:{}", line, col);
}

nlohmann::json parse_json_input(const std::string& text, const std::string& name) {
  try {
    return sdk::parse_bounded_json(text);
  } catch (const sdk::JsonLimitError& e) {
    const std::size_t at = e.byte() < text.size() ? e.byte() : 0;
    throw ConfigError(fmt::format("{}:{}: not JSON: {}", name, json_line_col(text, at), e.what()));
  } catch (const nlohmann::json::parse_error& e) {
    // nlohmann's byte is the count read when it failed, 1 past the culprit.
    throw ConfigError(fmt::format("{}:{}: not JSON: {}", name, json_line_col(text, e.byte > 0 ? e.byte - 1 : 0),
                                  e.what()));
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(fmt::format("{}: not JSON: {}", name, e.what()));  // a number too large, for one
  }
}

nlohmann::json read_json_input(const std::filesystem::path& file) {
  return parse_json_input(read_text_file(file), file.string());
}

}  // namespace arcmas
