#include "llm/llm_router.hpp"

#include <algorithm>

#include <fmt/format.h>
#include <spdlog/logger.h>

#include "arcmas/llm_reason.hpp"
#include "arcmas/toolkit/bounded_json.hpp"
#include "arcmas/toolkit/canonical_json.hpp"
#include "base/errors.hpp"
#include "base/sha256.hpp"
#include "llm/request_text.hpp"
#include "output/json_line.hpp"
#include "output/log.hpp"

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
// A request_hash the cassette's writer thread fills in: 64 characters, as
// the hex digest that takes its place.
constexpr std::string_view kHashPlaceholder = "0000000000000000000000000000000000000000000000000000000000000000";
static_assert(kHashPlaceholder.size() == 64);

/** At most @p n bytes of @p s, not cutting a UTF-8 sequence in two. */
std::string utf8_prefix(const std::string& s, std::size_t n) {
  if (s.size() <= n) return s;
  while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;
  return s.substr(0, n);
}

/** What an llm plugin's parameter schema says of it to the host. */
struct SchemaMarks {
  bool stand_in{false};      // "x-arcmas-stand-in": true: a stand-in, not a model
  bool in_process{false};    // "x-arcmas-in-process": true: answers without waiting on I/O
  std::string cassette_key;  // the parameter marked "x-arcmas-cassette": true
};

SchemaMarks schema_marks(const LoadedPlugin& plugin) {
  SchemaMarks marks;
  if (!plugin.descriptor->param_schema) return marks;
  // The instance has parsed and applied it already: here it parses.
  const auto schema = nlohmann::json::parse(plugin.descriptor->param_schema, nullptr, false);
  if (!schema.is_object()) return marks;
  marks.stand_in = schema.value("x-arcmas-stand-in", false);
  marks.in_process = schema.value("x-arcmas-in-process", false);
  if (const auto props = schema.find("properties"); props != schema.end() && props->is_object())
    for (const auto& [key, sub] : props->items())
      if (sub.is_object() && sub.value("x-arcmas-cassette", false)) marks.cassette_key = key;
  return marks;
}

/** Warn once of the calls whose recorded hash is not their request's. */
void warn_mismatched(const Cassette& c, const std::string& prefix) {
  if (c.mismatched_hashes() == 0) return;
  host_logger().warn(
      "{}replay: {} of {} calls in {} carry a request_hash that differs from the hash of their "
      "request; the recorded hashes are used",
      prefix, c.mismatched_hashes(), c.size(), c.file().string());
}

}  // namespace

LlmRouter::LlmRouter(Document& doc, PluginLoader& loader, std::uint64_t seed, const LlmReplay* replay) {
  if (!doc.json.contains("llm_backends")) return;
  std::shared_ptr<Cassette> replayed;
  if (replay) {
    replay_ = *replay;
    try {
      replayed = Cassette::read_file(replay->cassette);
    } catch (const std::exception& e) {
      throw ConfigError(e.what());
    }
    warn_mismatched(*replayed, "");
  }
  for (const auto& [name, spec] : doc.json.at("llm_backends").items()) {
    const std::string at = "/llm_backends/" + name;
    if (!spec.is_object() || !spec.contains("plugin") || !spec.at("plugin").is_string())
      throw ConfigError(locate(doc.map, at, "a backend needs 'plugin', the name of an llm plugin"));
    Backend b;
    b.name = name;
    b.plugin = spec.at("plugin").get<std::string>();
    if (replayed) {
      // Replaying: the cassette answers; the plugin is not even loaded.
      b.cassette = replayed;
      backends_.emplace(name, std::move(b));
      continue;
    }
    const LoadedPlugin* plugin = nullptr;
    try {
      plugin = &loader.load(b.plugin, ARCMAS_KIND_LLM);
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
    b.instance = std::make_unique<LlmInstance>(*plugin, view, at, context);
    const SchemaMarks marks = schema_marks(*plugin);
    b.stand_in = marks.stand_in;
    b.in_process = marks.in_process;
    if (!marks.cassette_key.empty() && spec.contains(marks.cassette_key) && spec.at(marks.cassette_key).is_string()) {
      // The plugin asks the host to answer from the cassette it names.
      try {
        b.cassette = Cassette::read_file(spec.at(marks.cassette_key).get<std::string>());
      } catch (const std::exception& e) {
        throw ConfigError(locate(doc.map, at + "/" + marks.cassette_key, e.what()));
      }
      warn_mismatched(*b.cassette, b.instance->plugin_name() + ": ");
    }
    backends_.emplace(name, std::move(b));
  }
}

LlmRouter::~LlmRouter() = default;

void LlmRouter::record_to(const std::filesystem::path& path, ResumeGate* resume, bool deduplicate,
                          int compression_level) {
  cassette_ = std::make_unique<Cassette::Writer>(path, resume, deduplicate, compression_level);
}

void LlmRouter::serve_recorded(const std::string& cassette_text) {
  recorded_ = Cassette::read_killed_run(cassette_text);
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

int32_t LlmRouter::call(std::size_t caller, const std::string& backend, std::string_view request,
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
  // A request in canonical form already (the project's agents write it so)
  // is hashed, recorded and sent as it is; any other is parsed and written
  // canonically. The tree is built only where a cassette reads it.
  const bool needs_tree = recorded_ || it->second.cassette || (cassette_ && cassette_->deduplicates());
  nlohmann::json parsed;
  std::optional<RequestText> canonical;
  if (!needs_tree && !request.empty() && request.front() == '{' && sdk::is_canonical_json(request, &slot.members) &&
      std::none_of(slot.members.begin(), slot.members.end(),
                   [](const sdk::JsonMember& m) { return m.key == "timeout_s"; })) {
    canonical.emplace(RequestText::of_canonical(request, slot.members));
  } else {
    try {
      parsed = sdk::parse_bounded_json(request);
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
    canonical.emplace(parsed);
  }
  RequestText& text = *canonical;
  // The engine's SHA-256, with the CPU's SHA instructions. A caller that
  // does not read the reply's hash (ARCMAS_LLM_CALL_HASH_UNREAD) gets ""
  // when nothing here needs the hash: the cassette's writer thread then
  // takes it, and without a cassette nobody does.
  const bool hash_unread = ARCMAS_LLM_REPLY2_HAS(reply->struct_size, call_flags) &&
                           (reply->call_flags & ARCMAS_LLM_CALL_HASH_UNREAD) != 0;
  // Here the hash is read to resume (the killed run's record), to answer
  // from a cassette and to compact a deduplicated line before it is written.
  const bool hash_needed_here = recorded_ || it->second.cassette || (cassette_ && cassette_->deduplicates());
  const bool hash_later = hash_unread && !hash_needed_here;
  if (!hash_later) slot.hash = sha256_hex(text.canonical());

  // Resuming: a call the killed run recorded is answered from its record,
  // and its cassette line is the recorded one.
  if (recorded_) {
    const double t_s = to_seconds(window_t_);
    if (const CassetteCall* r = recorded_->next_at(t_s, slot.name)) {
      if (r->hash != slot.hash) {
        slot.error = fmt::format(
            "resume refused: at t = {} s the request of {} has hash {}, the run recorded {} "
            "(the binary, a plugin or a prompt changed?)",
            t_s, slot.name, slot.hash, r->hash);
        return finish(ARCMAS_FATAL);
      }
      slot.text = r->response;
      slot.error = r->error;
      reason = r->reason_code();
      reply->latency_s = r->model_latency_s;
      reply->attempts = r->attempts.value_or(0);
      std::lock_guard<std::mutex> lock(mutex_);
      calls_sent_ += reply->attempts;
      count_use(backend, 0.0, r->prompt_tokens, r->cached_tokens);
      slot.cassette_lines.push_back(PendingLine{r->line, std::move(parsed), 0, 0, true, std::nullopt});
      return finish(r->status);
    }
  }

  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - window_start_).count();
  const double remaining = deadline_s_ - elapsed;
  int32_t status = ARCMAS_ERROR;
  double wall_s = 0;
  double queue_wait_s = 0;  // spent waiting for a slot of the backend's endpoints: not the poll's time
  std::string endpoint;
  unsigned attempts = 0;
  std::optional<std::int64_t> prompt_tokens, cached_tokens;  // as the server counted them
  if (remaining <= 0) {
    slot.error = "timeout: the poll deadline had passed before the request was sent";
    reason = ARCMAS_LLM_REASON_TIMEOUT;
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    if (it->second.cassette) {
      // Replaying: the recorded answer to the same request, as the backend gave it.
      CassetteAnswer a = it->second.cassette->answer(slot.hash, parsed);
      wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      attempts = a.attempts;
      slot.text = std::move(a.text);
      slot.error = std::move(a.error);
      status = a.status;
      reason = a.reason;
      reply->latency_s = a.latency_s;
      prompt_tokens = a.prompt_tokens;
      cached_tokens = a.cached_tokens;
    } else {
      const std::string sent = text.with_timeout(remaining);
      arcmas_llm_reply2 r = it->second.instance->complete(sent);
      wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      attempts = r.attempts;
      slot.text = r.text ? r.text : "";
      slot.error = r.error ? r.error : "";
      status = r.status;
      reason = r.reason;
      reply->latency_s = r.latency_s;
      if (r.endpoint) endpoint = r.endpoint;
      queue_wait_s = std::clamp(r.queue_wait_s, 0.0, wall_s);
      if (r.prompt_tokens >= 0) prompt_tokens = r.prompt_tokens;
      if (r.cached_tokens >= 0) cached_tokens = r.cached_tokens;
    }
    if (status == ARCMAS_OK && elapsed + wall_s - queue_wait_s > deadline_s_) {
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

  const std::string_view request_text = text.canonical();
  JsonLine line;
  line.reserve(request_text.size() + slot.text.size() + slot.error.size() + 512);
  line.number("t", to_seconds(window_t_))
      .string(caller_key(slot.kind), slot.name)
      .string("backend", backend)
      // Replaying, the plugin the document names: the one that answered then.
      .string("plugin", it->second.instance ? it->second.instance->plugin_name() : it->second.plugin);
  // Where the hash's hex digits go when the writer thread fills them in.
  const std::size_t hash_at = line.size() + std::string_view(",\"request_hash\":\"").size();
  line.string("request_hash", hash_later ? std::string_view(kHashPlaceholder) : std::string_view(slot.hash))
      .raw("request", request_text)
      .string("response", slot.text)
      .string("status", status == ARCMAS_OK ? "ok" : (status == ARCMAS_FATAL ? "fatal" : "error"))
      .string("error", slot.error);
  if (name_reason) line.string("reason", sdk::llm::kReasons[*coded]);
  line.number("latency_s", wall_s)
      .number("model_latency_s", reply->latency_s)
      .number("attempts", attempts);
  // Which endpoint answered, and the wait for its slot: wall-clock facts,
  // like latency_s, outside the request's hash and the result.
  if (!endpoint.empty()) line.string("endpoint", endpoint).number("queue_wait_s", queue_wait_s);
  // The server's prompt cache at the time: never part of the result (replay
  // and diff leave these out of their comparison, as they do latency_s).
  if (prompt_tokens) line.number("prompt_tokens", static_cast<double>(*prompt_tokens));
  if (cached_tokens) line.number("cached_tokens", static_cast<double>(*cached_tokens));
  {
    std::lock_guard<std::mutex> lock(mutex_);
    calls_sent_ += attempts;
    count_use(backend, wall_s, prompt_tokens, cached_tokens);
    if (may_block(backend)) window_may_block_ = true;
    PendingLine pending{std::move(line).take(), std::move(parsed), 0, request_text.size(), false, std::nullopt};
    pending.request_at = pending.line.find(",\"request\":") + 11;
    if (hash_later) pending.hash_at = hash_at;
    slot.cassette_lines.push_back(std::move(pending));
  }
  return finish(status);
}

void LlmRouter::end_window() {
  rethrow_deferred();
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto& s : slots_) {
    if (cassette_)
      for (auto& l : s.cassette_lines)
        cassette_->write(l.line, l.request, l.request_at, l.request_size, l.recorded, l.hash_at);
    s.cassette_lines.clear();
  }
  // The window's lines go to the cassette's writer thread; the simulation
  // does not wait for the disk (flush() and close_recording() do). Answers
  // that only an in-process stand-in or a cassette gave may wait for a
  // batch of windows: resuming a killed run computes them again, whereas a
  // server's answer, once the agents' logs hold it, must be on disk too.
  if (cassette_) cassette_->hand_over(!window_may_block_);
  window_may_block_ = false;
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

void LlmRouter::count_use(const std::string& backend, double latency_s, std::optional<std::int64_t> prompt_tokens,
                          std::optional<std::int64_t> cached_tokens) {
  Use& u = use_[backend];
  ++u.calls;
  u.latency_s += latency_s;
  if (prompt_tokens || cached_tokens) {
    ++u.calls_with_tokens;
    u.prompt_tokens += prompt_tokens.value_or(0);
    u.cached_tokens += cached_tokens.value_or(0);
  }
}

nlohmann::json LlmRouter::backend_use() const {
  std::lock_guard<std::mutex> lock(mutex_);
  nlohmann::json out = nlohmann::json::object();
  for (const auto& [name, u] : use_)
    out[name] = {{"calls", u.calls},
                 {"latency_s", u.latency_s},
                 {"calls_with_tokens", u.calls_with_tokens},
                 {"prompt_tokens", u.prompt_tokens},
                 {"cached_tokens", u.cached_tokens}};
  return out;
}

long LlmRouter::calls_sent() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return calls_sent_;
}

void LlmRouter::flush() {
  rethrow_deferred();
  if (cassette_) cassette_->flush();
}

std::optional<FileHash> LlmRouter::close_recording() {
  rethrow_deferred();
  if (!cassette_) return std::nullopt;
  cassette_->close();
  return cassette_->written_hash();
}

nlohmann::json LlmRouter::plugin_list() const {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& [name, b] : backends_) {
    const std::string role = "llm:" + name;
    if (!b.instance) {
      // Replaying: what the recorded run's manifest says answered the
      // role, and the cassette that answers it now.
      nlohmann::json entry = {{"role", role}, {"plugin", b.plugin}};
      for (const auto& p : replay_->recorded_plugins)
        if (p.is_object() && p.value("role", std::string()) == role) entry = p;
      entry["replayed_from"] = std::filesystem::absolute(b.cassette->file()).lexically_normal().string();
      out.push_back(std::move(entry));
      continue;
    }
    out.push_back({{"role", role},
                   {"plugin", b.instance->plugin_name()},
                   {"version", b.instance->plugin_version()},
                   {"file", b.instance->path().filename().string()},
                   {"sha256", sha256_file(b.instance->path())}});
    if (b.stand_in) out.back()["stand_in"] = true;
  }
  return out;
}

}  // namespace arcmas
