#include "llm/cassette.hpp"

#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "arcmas/llm_reason.hpp"
#include "arcmas/toolkit/bounded_json.hpp"
#include "arcmas/toolkit/request_hash.hpp"
#include "codec/output_file.hpp"
#include "output/background_line_writer.hpp"

namespace arcmas {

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

int32_t status_code(const std::string& status) {
  return status == "ok" ? ARCMAS_OK : status == "fatal" ? ARCMAS_FATAL
                                                        : ARCMAS_ERROR;
}

/** The caller's name: the line's "agent", "controller" or "supervisor". */
std::string caller_of(const nlohmann::json& j) {
  std::string caller;
  for (const char* k : {"agent", "controller", "supervisor"})
    if (j.contains(k) && j[k].is_string()) caller = j[k].get<std::string>();
  return caller;
}

}  // namespace

std::unique_ptr<Cassette> Cassette::read_file(const std::filesystem::path& file) {
  std::unique_ptr<Cassette> c(new Cassette);
  c->file_ = file;
  const std::string path = file.string();
  // Plain, gzip (.gz) or zstd (.zst). What read_output says names the file
  // and, for damaged data, the byte.
  std::string text;
  try {
    text = read_output(file).text;
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("cannot read the cassette: ") + e.what());
  }
  std::istringstream in(text);
  std::string line;
  std::size_t line_no = 0;
  int format = 1;
  cassette::MessageTable messages;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    auto bad = [&](const std::string& why) {
      return std::runtime_error(fmt::format("{}:{}: {}", path, line_no, why));
    };
    nlohmann::json j;
    try {
      j = sdk::parse_bounded_json(line);
    } catch (const sdk::JsonLimitError& e) {
      throw bad(e.what());
    } catch (const nlohmann::json::exception&) {
      throw bad("not a JSON object (unparsable line)");
    }
    if (!j.is_object()) throw bad("expected a JSON object");
    if (const int f = cassette::header_format(j)) {
      if (line_no != 1) throw bad("a cassette header is only allowed on the first line");
      if (f != cassette::kDeduplicatedFormat)
        throw bad(fmt::format("cassette format {} is not known to this replay backend (it reads 1 and 2)", f));
      format = f;
      continue;
    }
    if (!j.contains("request_hash") || !j["request_hash"].is_string() ||
        !is_hex64(j["request_hash"].get<std::string>()))
      throw bad("\"request_hash\" must be 64 lower-case hex digits");
    if (!j.contains("request")) throw bad("missing \"request\"");
    if (!j.contains("status") || !j["status"].is_string()) throw bad("missing \"status\"");
    const std::string status = j["status"].get<std::string>();
    CassetteCall call;
    if (status == "ok") {
      if (!j.contains("response") || !j["response"].is_string())
        throw bad("status \"ok\" needs the raw answer text in \"response\" (a string)");
    } else if (status != "error" && status != "fatal") {
      throw bad("\"status\" must be \"ok\", \"error\" or \"fatal\", got \"" + status + "\"");
    }
    call.status = status_code(status);
    if (j.contains("response") && j["response"].is_string()) call.response = j["response"].get<std::string>();
    if (j.contains("error") && j["error"].is_string()) call.error = j["error"].get<std::string>();
    if (j.contains("reason") && j["reason"].is_string()) call.reason = j["reason"].get<std::string>();
    if (j.contains("model_latency_s") && j["model_latency_s"].is_number())
      call.model_latency_s = j["model_latency_s"].get<double>();
    if (j.contains("attempts") && j["attempts"].is_number_unsigned()) call.attempts = j["attempts"].get<unsigned>();
    if (j.contains("prompt_tokens") && j["prompt_tokens"].is_number_integer())
      call.prompt_tokens = j["prompt_tokens"].get<std::int64_t>();
    if (j.contains("cached_tokens") && j["cached_tokens"].is_number_integer())
      call.cached_tokens = j["cached_tokens"].get<std::int64_t>();
    if (j.contains("t") && j["t"].is_number()) call.t = j["t"].get<double>();
    call.caller = caller_of(j);
    call.hash = j["request_hash"].get<std::string>();

    // The recorded hash is the key; the recorded request only cross-checks it.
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
      auto parsed = sdk::parse_bounded_json_or_discarded(req.get<std::string>());
      if (!parsed.is_discarded()) again = llm_request::request_hash_of(parsed);
    }
    if (!again.empty() && again != call.hash) ++c->mismatched_;
    call.line = std::move(line);
    c->add(std::move(call));
  }
  if (c->calls_.empty()) throw std::runtime_error("the cassette " + path + " holds no recorded calls");
  return c;
}

std::unique_ptr<Cassette> Cassette::read_killed_run(const std::string& text) {
  std::unique_ptr<Cassette> c(new Cassette);
  std::size_t pos = 0;
  while (pos < text.size()) {
    const auto end = text.find('\n', pos);
    if (end == std::string::npos) break;  // a torn last line is not a record
    std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    const auto j = sdk::parse_bounded_json_or_discarded(line);
    if (!j.is_object() || !j.contains("t") || !j["t"].is_number()) continue;
    CassetteCall call;
    call.t = j["t"].get<double>();
    call.caller = caller_of(j);
    call.hash = j.value("request_hash", "");
    call.response = j.value("response", "");
    call.error = j.value("error", "");
    call.status = status_code(j.value("status", "error"));
    if (j.contains("reason") && j["reason"].is_string()) call.reason = j["reason"].get<std::string>();
    call.model_latency_s = j.value("model_latency_s", 0.0);
    call.attempts = j.value("attempts", 0u);
    if (j.contains("prompt_tokens") && j["prompt_tokens"].is_number_integer())
      call.prompt_tokens = j["prompt_tokens"].get<std::int64_t>();
    if (j.contains("cached_tokens") && j["cached_tokens"].is_number_integer())
      call.cached_tokens = j["cached_tokens"].get<std::int64_t>();
    call.line = std::move(line);
    c->add(std::move(call));
  }
  return c;
}

void Cassette::add(CassetteCall call) {
  const std::size_t i = calls_.size();
  if (call.t) by_time_[{*call.t, call.caller}].push_back(i);
  by_hash_[call.hash].push_back(i);
  calls_.push_back(std::move(call));
}

const CassetteCall* Cassette::next_at(double t_s, const std::string& caller) {
  const std::pair<double, std::string> key{t_s, caller};
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = by_time_.find(key);
  if (it == by_time_.end()) return nullptr;
  std::size_t& used = time_cursor_[key];
  return used < it->second.size() ? &calls_[it->second[used++]] : nullptr;
}

int32_t CassetteCall::reason_code() const {
  if (status != ARCMAS_ERROR) return ARCMAS_LLM_REASON_NONE;
  const auto named = reason.empty() ? std::nullopt : sdk::llm::reason_named(reason);
  return sdk::llm::code_of(named ? *named : sdk::llm::classify_error(error));
}

CassetteAnswer Cassette::answer(const std::string& hash, const nlohmann::json& request) {
  CassetteAnswer a;
  const CassetteCall* found = nullptr;
  std::size_t used = 0;
  const auto it = by_hash_.find(hash);
  if (it != by_hash_.end()) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::size_t& next = hash_cursor_[hash];
    used = next;
    if (next < it->second.size()) found = &calls_[it->second[next++]];
  }
  if (!found) {
    a.status = ARCMAS_FATAL;
    a.error = "replay: no recorded answer for request " + hash;
    if (it != by_hash_.end()) a.error += " (all " + std::to_string(used) + " recorded answers already used)";
    a.error += ": " + utf8_prefix(last_user_message(request), 200);
    return a;
  }
  a.status = found->status;
  a.reason = found->reason_code();
  if (found->status == ARCMAS_OK) {
    a.text = found->response;
  } else {
    a.error = found->error.empty() ? "recorded error" : found->error;
    // An over-size answer plays back as the same too_large error, so the
    // operator falls through for the same reason.
    if (found->reason == "too_large" && a.error.rfind("too_large", 0) != 0) a.error = "too_large: " + a.error;
  }
  // The latency the backend itself reported (modelled for a stand-in, the
  // exchange's wall time for a live server), played back as recorded so
  // that the agents log what they logged then; the host's own wall-clock
  // "latency_s" of the call is not played back.
  a.latency_s = found->model_latency_s;
  a.attempts = found->attempts.value_or(1);
  // The server's token counts then, so a replayed run reports what the
  // recorded one did (never compared: they are no part of the answer).
  a.prompt_tokens = found->prompt_tokens;
  a.cached_tokens = found->cached_tokens;
  return a;
}

Cassette::Writer::Writer(const std::filesystem::path& path, ResumeGate* resume, bool deduplicate,
                         int compression_level)
    : out_(std::make_unique<BackgroundLineWriter>(path, resume, compression_level)), deduplicate_(deduplicate) {
  if (deduplicate_) out_->line(cassette::header_line());
}

Cassette::Writer::~Writer() = default;

void Cassette::Writer::write(std::string& line, const nlohmann::json& request, std::size_t request_at,
                             std::size_t request_size, bool recorded, std::optional<std::size_t> hash_at) {
  const BackgroundLineWriter::LineHash hash{hash_at.value_or(0), request_at, request_size};
  if (deduplicate_) {
    // Compacting moves the request: the router hashes it itself then.
    if (hash_at) throw std::logic_error("a deduplicated cassette's line must carry its request_hash");
    const nlohmann::json compacted = messages_.compact(request);
    if (!recorded) line.replace(request_at, request_size, compacted.dump());
  }
  out_->line(line, hash_at ? &hash : nullptr);
}

void Cassette::Writer::hand_over(bool batch) { out_->hand_over(batch); }

void Cassette::Writer::flush() { out_->flush(); }

void Cassette::Writer::close() { out_->close(); }

std::optional<FileHash> Cassette::Writer::written_hash() const { return out_->written_hash(); }

}  // namespace arcmas
