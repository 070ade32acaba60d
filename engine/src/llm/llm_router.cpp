#include "llm/llm_router.hpp"

#include <fmt/format.h>

#include "arcmas/llm_reason.hpp"
#include "arcmas/toolkit/request_hash.hpp"
#include "base/errors.hpp"
#include "llm/request_text.hpp"
#include "output/json_line.hpp"
#include "base/sha256.hpp"

namespace arcmas {

namespace {

/** The cassette's key for the caller: agents keep the original "agent". */
const char* caller_key(LlmCallerKind kind) {
  switch (kind) {
    case LlmCallerKind::agent: return "agent";
    case LlmCallerKind::controller: return "controller";
    case LlmCallerKind::supervisor: return "supervisor";
  }
  return "caller";
}

/** How much of an over-size answer the cassette keeps. */
constexpr std::size_t kTooLargeKeptBytes = 4096;

/** At most @p n bytes of @p s, not cutting a UTF-8 sequence in two. */
std::string utf8_prefix(const std::string& s, std::size_t n) {
  if (s.size() <= n) return s;
  while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;
  return s.substr(0, n);
}

}  // namespace

LlmRouter::LlmRouter(Document& doc, PluginLoader& loader, std::uint64_t seed) {
  if (!doc.json.contains("llm_backends")) return;
  for (const auto& [name, spec] : doc.json.at("llm_backends").items()) {
    const std::string at = "/llm_backends/" + name;
    if (!spec.is_object() || !spec.contains("plugin") || !spec.at("plugin").is_string())
      throw ConfigError(locate(doc.map, at, "a backend needs 'plugin', the name of an llm plugin"));
    const LoadedPlugin* plugin = nullptr;
    try {
      plugin = &loader.load(spec.at("plugin").get<std::string>(), ARCMAS_KIND_LLM);
    } catch (const std::exception& e) {
      throw ConfigError(locate(doc.map, at + "/plugin", e.what()));
    }
    // The backend's parameters are its entry without the `plugin` key.
    Document view;
    view.map = doc.map;
    view.json = nlohmann::json::object();
    view.json["llm_backends"][name] = spec;
    view.json["llm_backends"][name].erase("plugin");
    nlohmann::json context = {{"name", name}, {"seed", seed}};
    Backend b;
    b.name = name;
    b.instance = std::make_unique<LlmInstance>(*plugin, view, at, context);
    backends_.emplace(name, std::move(b));
  }
}

LlmRouter::~LlmRouter() = default;

void LlmRouter::record_to(const std::filesystem::path& path, ResumeGate* resume, bool deduplicate,
                          int compression_level) {
  cassette_ = std::make_unique<LineWriter>(path, resume, compression_level);
  deduplicate_ = deduplicate;
  if (deduplicate_) cassette_->line(cassette::header_line());
}

void LlmRouter::serve_recorded(const std::string& cassette_text) {
  std::size_t pos = 0;
  while (pos < cassette_text.size()) {
    const auto end = cassette_text.find('\n', pos);
    if (end == std::string::npos) break;  // a torn last line is not a record
    const std::string line = cassette_text.substr(pos, end - pos);
    pos = end + 1;
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_object() || !j.contains("t") || !j["t"].is_number()) continue;
    std::string caller;
    for (const char* k : {"agent", "controller", "supervisor"})
      if (j.contains(k) && j[k].is_string()) caller = j[k].get<std::string>();
    Recorded r;
    r.hash = j.value("request_hash", "");
    r.line = line;
    r.text = j.value("response", "");
    r.error = j.value("error", "");
    const std::string status = j.value("status", "error");
    r.status = status == "ok" ? ARCMAS_OK : status == "fatal" ? ARCMAS_FATAL : ARCMAS_ERROR;
    if (r.status == ARCMAS_ERROR) {
      // A line names its reason where the error text would read as another.
      const auto named = j.contains("reason") && j["reason"].is_string()
                             ? sdk::llm::reason_named(j["reason"].get<std::string>())
                             : std::nullopt;
      r.reason = sdk::llm::code_of(named ? *named : sdk::llm::classify_error(r.error));
    }
    r.model_latency_s = j.value("model_latency_s", 0.0);
    r.attempts = j.value("attempts", 0u);
    recorded_[{j["t"].get<double>(), caller}].push_back(std::move(r));
  }
}

std::size_t LlmRouter::add_caller(LlmCallerKind kind, const std::string& name) {
  Slot s;
  s.kind = kind;
  s.name = name;
  slots_.push_back(std::move(s));
  return slots_.size() - 1;
}

void LlmRouter::begin_window(SimTime t) {
  window_t_ = t;
  window_start_ = std::chrono::steady_clock::now();
}

int32_t LlmRouter::call(std::size_t caller, const std::string& backend, const std::string& request,
                        arcmas_llm_reply2* reply) {
  Slot& slot = slots_.at(caller);
  slot.text.clear();
  slot.error.clear();
  slot.hash.clear();
  int32_t reason = ARCMAS_LLM_REASON_NONE;
  auto finish = [&](int32_t status) {
    reply->status = status;
    reply->reason = status == ARCMAS_ERROR ? reason : ARCMAS_LLM_REASON_NONE;
    reply->text = slot.text.c_str();
    reply->error = slot.error.c_str();
    reply->request_hash = slot.hash.c_str();
    return status;
  };
  reply->latency_s = 0;
  reply->attempts = 0;

  auto it = backends_.find(backend);
  if (it == backends_.end()) {
    std::string known;
    for (const auto& [n, _] : backends_) known += (known.empty() ? "" : ", ") + n;
    slot.error = fmt::format("no LLM backend named '{}' (configured: {})", backend, known.empty() ? "none" : known);
    reason = ARCMAS_LLM_REASON_TRANSPORT;
    return finish(ARCMAS_ERROR);
  }
  nlohmann::json parsed;
  try {
    parsed = nlohmann::json::parse(request);
  } catch (const std::exception& e) {
    slot.error = std::string("the request is not JSON: ") + e.what();
    reason = ARCMAS_LLM_REASON_TRANSPORT;
    return finish(ARCMAS_ERROR);
  }
  if (!parsed.is_object()) {
    slot.error = "the request is not a JSON object";
    reason = ARCMAS_LLM_REASON_TRANSPORT;
    return finish(ARCMAS_ERROR);
  }
  parsed.erase("timeout_s");
  // The canonical text is hashed, recorded and, with the timeout added,
  // sent: one serialisation of the request serves all three.
  RequestText text(parsed);
  slot.hash = sha256_hex(text.canonical());  // the engine's, with the CPU's SHA instructions

  // Resuming: a call the killed run recorded is answered from its record,
  // and its cassette line is the recorded one.
  if (!recorded_.empty()) {
    const std::pair<double, std::string> key{to_seconds(window_t_), slot.name};
    std::lock_guard<std::mutex> lock(mutex_);
    auto rec = recorded_.find(key);
    if (rec != recorded_.end()) {
      std::size_t& used = recorded_used_[key];
      if (used < rec->second.size()) {
        const Recorded& r = rec->second[used++];
        if (r.hash != slot.hash) {
          slot.error = fmt::format("resume refused: at t = {} s the request of {} has hash {}, the run recorded {} "
                                   "(the binary, a plugin or a prompt changed?)",
                                   key.first, slot.name, slot.hash, r.hash);
          return finish(ARCMAS_FATAL);
        }
        slot.text = r.text;
        slot.error = r.error;
        reason = r.reason;
        reply->latency_s = r.model_latency_s;
        reply->attempts = r.attempts;
        calls_sent_ += r.attempts;
        slot.cassette_lines.push_back(PendingLine{r.line, std::move(parsed), 0, 0, true});
        return finish(r.status);
      }
    }
  }

  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - window_start_).count();
  const double remaining = deadline_s_ - elapsed;
  int32_t status = ARCMAS_ERROR;
  double wall_s = 0;
  unsigned attempts = 0;
  if (remaining <= 0) {
    slot.error = "timeout: the poll deadline had passed before the request was sent";
    reason = ARCMAS_LLM_REASON_TIMEOUT;
  } else {
    const std::string sent = text.with_timeout(remaining);
    const auto t0 = std::chrono::steady_clock::now();
    arcmas_llm_reply2 r = it->second.instance->complete(sent);
    wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    attempts = r.attempts;
    slot.text = r.text ? r.text : "";
    slot.error = r.error ? r.error : "";
    status = r.status;
    reason = r.reason;
    reply->latency_s = r.latency_s;
    if (status == ARCMAS_OK && elapsed + wall_s > deadline_s_) {
      status = ARCMAS_ERROR;
      reason = ARCMAS_LLM_REASON_TIMEOUT;
      slot.error = fmt::format("timeout: the answer came after the poll deadline ({} s)", deadline_s_);
    }
  }
  reply->attempts = attempts;

  // An over-size answer (the backend's max_response_bytes) is an error
  // with reason too_large; the cassette keeps only its first few KB.
  const bool too_large = status == ARCMAS_ERROR && reason == ARCMAS_LLM_REASON_TOO_LARGE;
  if (too_large) slot.text = utf8_prefix(slot.text, kTooLargeKeptBytes);
  // The line names the reason where its error text would read as another
  // (never for this project's backends, whose texts begin with it), so that
  // a replay or a resume serves the reason the backend gave.
  const auto coded = sdk::llm::reason_of_code(reason);
  const bool name_reason =
      status == ARCMAS_ERROR && coded && (too_large || sdk::llm::classify_error(slot.error) != *coded);

  const std::string request_text = text.take_canonical();
  JsonLine line;
  line.number("t", to_seconds(window_t_))
      .string(caller_key(slot.kind), slot.name)
      .string("backend", backend)
      .string("plugin", it->second.instance->plugin_name())
      .string("request_hash", slot.hash)
      .raw("request", request_text)
      .string("response", slot.text)
      .string("status", status == ARCMAS_OK ? "ok" : (status == ARCMAS_FATAL ? "fatal" : "error"))
      .string("error", slot.error);
  if (name_reason) line.string("reason", sdk::llm::kReasons[*coded]);
  line.number("latency_s", wall_s)
      .number("model_latency_s", reply->latency_s)
      .number("attempts", attempts);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    calls_sent_ += attempts;
    PendingLine pending{line.str(), std::move(parsed), 0, request_text.size(), false};
    pending.request_at = pending.line.find(",\"request\":") + 11;
    slot.cassette_lines.push_back(std::move(pending));
  }
  return finish(status);
}

void LlmRouter::end_window() {
  rethrow_deferred();
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& s : slots_) {
    if (cassette_)
      for (auto& l : s.cassette_lines) write_line(l);
    s.cassette_lines.clear();
  }
  if (cassette_) cassette_->flush();
}

void LlmRouter::write_line(PendingLine& p) {
  if (deduplicate_) {
    // Compacted in the order the lines are written, recorded or not, so
    // the table is the one a reader of the file builds.
    const nlohmann::json compacted = messages_.compact(p.request);
    if (!p.recorded) p.line.replace(p.request_at, p.request_size, compacted.dump());
  }
  cassette_->line(p.line);
}

void LlmRouter::end_window_deferred() noexcept {
  try {
    end_window();
  } catch (const std::exception& e) {
    if (deferred_error_.empty()) deferred_error_ = e.what();
  } catch (...) {
    if (deferred_error_.empty()) deferred_error_ = "the cassette could not be written";
  }
}

void LlmRouter::rethrow_deferred() {
  if (!deferred_error_.empty()) throw RunError(deferred_error_);
}

long LlmRouter::calls_sent() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return calls_sent_;
}

void LlmRouter::flush() {
  rethrow_deferred();
  if (cassette_) cassette_->flush();
}

nlohmann::json LlmRouter::plugin_list() const {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& [name, b] : backends_)
    out.push_back({{"role", "llm:" + name},
                   {"plugin", b.instance->plugin_name()},
                   {"version", b.instance->plugin_version()},
                   {"file", b.instance->path().filename().string()},
                   {"sha256", sha256_file(b.instance->path())}});
  return out;
}

}  // namespace arcmas
