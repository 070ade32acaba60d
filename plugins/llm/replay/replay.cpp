#include "replay.hpp"

#include <cmath>
#include <sstream>

#include "replay_schema.hpp"
#include "arcmas/toolkit/cassette_format.hpp"
#include "arcmas/toolkit/request_hash.hpp"
#include "codec/output_file.hpp"

namespace arcmas::plugins {

namespace {

bool is_hex64(const std::string& s) {
  if (s.size() != 64) return false;
  for (char c : s)
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  return true;
}

/** At most @p n bytes of @p s, not cutting a UTF-8 sequence in two. */
std::string utf8_prefix(const std::string& s, std::size_t n) {
  if (s.size() <= n) return s;
  while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;
  return s.substr(0, n);
}

/** The content of the last user message, for error messages. */
std::string last_user_message(const nlohmann::json& request) {
  if (!request.is_object() || !request.contains("messages") || !request["messages"].is_array())
    return "(no messages)";
  const auto& msgs = request["messages"];
  for (auto it = msgs.rbegin(); it != msgs.rend(); ++it) {
    if (!it->is_object() || it->value("role", std::string{}) != "user") continue;
    const auto& c = (*it)["content"];
    return c.is_string() ? c.get<std::string>() : c.dump();
  }
  return "(no user message)";
}

}  // namespace

ReplayBackend::ReplayBackend(const sdk::Params& params, const sdk::Context&, sdk::Host& host) {
  const std::string key = params.path("cassette");
  const std::string path = params.string("cassette");
  // Plain, gzip (.gz) or zstd (.zst); format 1 or 2 (see
  // arcmas/toolkit/cassette_format.hpp). A torn last line of a killed run is
  // not a record.
  std::string text;
  try {
    text = read_output(path).text;
  } catch (const std::exception& e) {
    // What read_output says names the file and, for damaged data, the byte.
    throw sdk::ParamError(key, std::string("cannot read the cassette: ") + e.what());
  }
  std::istringstream in(text);

  std::string line;
  std::size_t line_no = 0, mismatched = 0;
  int format = 1;
  cassette::MessageTable messages;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = path + ":" + std::to_string(line_no) + ": ";
    auto bad = [&](const std::string& why) { return sdk::ParamError(key, where + why); };

    auto j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded()) throw bad("not a JSON object (unparsable line)");
    if (!j.is_object()) throw bad("expected a JSON object");
    if (const int f = cassette::header_format(j)) {
      if (line_no != 1) throw bad("a cassette header is only allowed on the first line");
      if (f != cassette::kDeduplicatedFormat)
        throw bad("cassette format " + std::to_string(f) + " is not known to this replay backend (it reads 1 and 2)");
      format = f;
      continue;
    }
    if (!j.contains("request_hash") || !j["request_hash"].is_string() ||
        !is_hex64(j["request_hash"].get<std::string>()))
      throw bad("\"request_hash\" must be 64 lower-case hex digits");
    if (!j.contains("request")) throw bad("missing \"request\"");
    if (!j.contains("status") || !j["status"].is_string()) throw bad("missing \"status\"");
    const std::string status = j["status"].get<std::string>();

    Recorded r;
    if (status == "ok") {
      if (!j.contains("response") || !j["response"].is_string())
        throw bad("status \"ok\" needs the raw answer text in \"response\" (a string)");
      r.text = j["response"].get<std::string>();
    } else if (status == "error" || status == "fatal") {
      r.ok = false;
      r.fatal = status == "fatal";
      r.error = j.contains("error") && j["error"].is_string() && !j["error"].get<std::string>().empty()
                    ? j["error"].get<std::string>()
                    : "recorded error";
      // An error plays back with the reason it was recorded with: the one
      // the line names where its text would read as another, else the one
      // the text names. An over-size answer plays back as the same
      // too_large error, text included.
      const std::optional<sdk::llm::Reason> named =
          j.contains("reason") && j["reason"].is_string() ? sdk::llm::reason_named(j["reason"].get<std::string>())
                                                          : std::nullopt;
      if (named == sdk::llm::kTooLarge && r.error.rfind("too_large", 0) != 0) r.error = "too_large: " + r.error;
      if (!r.fatal) r.reason = named ? *named : sdk::llm::classify_error(r.error);
    } else {
      throw bad("\"status\" must be \"ok\", \"error\" or \"fatal\", got \"" + status + "\"");
    }
    // The latency the backend itself reported (modelled for a stand-in, the
    // exchange's wall time for a live server), played back as recorded so
    // that the agents log what they logged then. The host's own wall-clock
    // "latency_s" of the call is not played back.
    if (j.contains("model_latency_s") && j["model_latency_s"].is_number())
      r.latency_s = j["model_latency_s"].get<double>();
    if (j.contains("attempts") && j["attempts"].is_number_unsigned())
      r.attempts = j["attempts"].get<unsigned>();

    // The recorded hash is the key; the recorded request only cross-checks it.
    const std::string hash = j["request_hash"].get<std::string>();
    auto& req = j["request"];
    if (format == cassette::kDeduplicatedFormat) {
      std::string missing;
      if (!messages.expand(req, missing))
        throw bad("\"content_sha256\" or \"shared_sha256\" " + missing + " names nothing an earlier line holds");
    }
    std::string again;
    if (req.is_object()) {
      again = llm_request::request_hash_of(req);
    } else if (req.is_string()) {
      auto parsed = nlohmann::json::parse(req.get<std::string>(), nullptr, false);
      if (!parsed.is_discarded()) again = llm_request::request_hash_of(parsed);
    }
    if (!again.empty() && again != hash) ++mismatched;

    calls_[hash].push_back(std::move(r));
    ++count_;
  }
  if (count_ == 0) throw sdk::ParamError(key, "the cassette " + path + " holds no recorded calls");
  if (mismatched > 0)
    host.warn("replay: " + std::to_string(mismatched) + " of " + std::to_string(count_) +
              " calls in " + path +
              " carry a request_hash that differs from the hash of their request; the "
              "recorded hashes are used");
}

sdk::LlmBackend::Reply ReplayBackend::complete(const std::string& request_json) {
  const auto request = nlohmann::json::parse(request_json);
  const std::string hash = llm_request::request_hash_of(request);
  Reply r;
  r.latency_s = 0.0;
  r.attempts = 0;

  const Recorded* found = nullptr;
  std::size_t used = 0;
  auto it = calls_.find(hash);
  if (it != calls_.end()) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::size_t& next = next_[hash];
    used = next;
    if (next < it->second.size()) found = &it->second[next++];
  }
  if (!found) {
    r.fatal = true;
    r.error = "replay: no recorded answer for request " + hash;
    if (it != calls_.end())
      r.error += " (all " + std::to_string(used) + " recorded answers already used)";
    r.error += ": " + utf8_prefix(last_user_message(request), 200);
    return r;
  }
  r.ok = found->ok;
  r.fatal = found->fatal;
  r.text = found->text;
  r.error = found->error;
  r.reason = found->reason;
  r.latency_s = found->latency_s;
  r.attempts = found->attempts;
  return r;
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::ReplayBackend, "replay", "0.1.0", replay_param_schema)
