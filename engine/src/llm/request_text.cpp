#include "llm/request_text.hpp"

#include <algorithm>
#include <stdexcept>
#include <string_view>

#include "arcmas/toolkit/dumped_json.hpp"  // append_dumped_number

namespace arcmas {

namespace {
constexpr const char* kTimeoutKey = "timeout_s";
}  // namespace

RequestText::RequestText(const nlohmann::json& request) {
  if (!request.is_object()) throw std::invalid_argument("an LLM request must be a JSON object");
  // dump() writes an object as {"key":value,...} in the map's (sorted) key
  // order: the same pieces, written one member at a time, mark where
  // "timeout_s" would fall.
  text_.assign(1, '{');
  bool placed = false;
  for (auto it = request.begin(); it != request.end(); ++it) {
    if (it.key() == kTimeoutKey) throw std::invalid_argument("the canonical request has no timeout_s");
    if (it != request.begin()) text_ += ',';
    if (!placed && it.key() > std::string(kTimeoutKey)) {
      insert_at_ = text_.size();
      before_member_ = true;
      placed = true;
    }
    text_ += nlohmann::json(it.key()).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    text_ += ':';
    text_ += it.value().dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  }
  if (!placed) insert_at_ = text_.size();
  text_ += '}';
}

RequestText RequestText::of_canonical(std::string_view text, const std::vector<sdk::JsonMember>& members) {
  RequestText r;
  r.borrowed_text_ = text;
  r.borrowed_ = true;
  // Before the first key that sorts after "timeout_s", else before the '}'.
  const auto after = std::find_if(members.begin(), members.end(),
                                  [](const sdk::JsonMember& m) { return m.key > std::string_view(kTimeoutKey); });
  if (after != members.end()) {
    r.insert_at_ = static_cast<std::size_t>(after->key.data() - text.data()) - 1;  // at its opening quote
    r.before_member_ = true;
  } else {
    r.insert_at_ = text.size() - 1;
  }
  return r;
}

std::string RequestText::with_timeout(double timeout_s) const {
  std::string number;
  sdk::append_dumped_number(number, timeout_s);
  const std::string_view text = canonical();
  std::string out;
  out.reserve(text.size() + number.size() + 16);
  out += text.substr(0, insert_at_);
  if (!before_member_ && insert_at_ != 1) out += ',';  // after the last member
  out += "\"timeout_s\":";
  out += number;
  if (before_member_) out += ',';
  out += text.substr(insert_at_);
  return out;
}

}  // namespace arcmas
