// An LLM request's two texts from one serialisation: the canonical text
// (what is hashed and recorded in the cassette) and the text sent to the
// backend, which is the same with the host's "timeout_s" in its sorted
// place. A prompt of several kilobytes made each extra dump() a large share
// of a call's host-side cost; the texts are byte for byte what
// llm_request::canonical_request() and nlohmann's dump() write.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "arcmas/toolkit/canonical_json.hpp"

namespace arcmas {

class RequestText {
 public:
  /** @p request: a JSON object with no top-level "timeout_s". */
  explicit RequestText(const nlohmann::json& request);
  /** From a text that is canonical already (sdk::is_canonical_json) and an
   *  object without "timeout_s", whose top-level @p members the check gave.
   *  The text is not copied: it must outlive the RequestText. */
  static RequestText of_canonical(std::string_view text, const std::vector<sdk::JsonMember>& members);

  /** The canonical text: compact, keys sorted. */
  std::string_view canonical() const { return borrowed_ ? borrowed_text_ : std::string_view(text_); }
  /** The canonical text with "timeout_s": @p timeout_s added. */
  std::string with_timeout(double timeout_s) const;

 private:
  RequestText() = default;
  std::string text_;                 // the text written here, or
  std::string_view borrowed_text_;   // the caller's canonical text
  bool borrowed_{false};
  std::size_t insert_at_{1};   // where the "timeout_s" member goes
  bool before_member_{false};  // a member follows it (else it is the last)
};

}  // namespace arcmas
