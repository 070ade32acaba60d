// The router over a cassette: replay (every call answered from a recorded
// cassette by request hash, as `arcmas replay` runs), a backend whose
// plugin hands its cassette to the host (the replay plugin), resume (the
// killed run's calls by time and caller), and the stand-in mark a plugin's
// schema gives its backend.
#include <catch2/catch.hpp>

#include <fstream>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "arcmas/llm_reason.hpp"
#include "arcmas/toolkit/cassette_format.hpp"
#include "arcmas/toolkit/request_hash.hpp"
#include "codec/compression.hpp"
#include "base/errors.hpp"
#include "llm/llm_router.hpp"
#include "test_support.hpp"

using namespace arcmas;
using namespace arcmas::test;
using nlohmann::json;
namespace fs = std::filesystem;
namespace hash = arcmas::llm_request;

namespace {

json request(const std::string& state, double timeout_s = -1) {
  json r = {{"messages",
             {{{"role", "system"}, {"content", "sys"}},
              {{"role", "user"}, {"content", "rules"}},
              {{"role", "assistant"}, {"content", "Understood."}},
              {{"role", "user"}, {"content", state}}}},
            {"schema", {{"type", "object"}}},
            {"schema_name", "operator_output"},
            {"max_tokens", 200}};
  if (timeout_s >= 0) r["timeout_s"] = timeout_s;
  return r;
}

/** One line as the host records it. */
std::string line(const json& req, const std::string& response, const std::string& status = "ok",
                 const std::string& error = "") {
  return json{{"request_hash", hash::request_hash_of(req)},
              {"request", req},
              {"response", response},
              {"status", status},
              {"error", error},
              {"latency_s", 0.0},
              {"attempts", 1}}
             .dump() +
         "\n";
}

struct Reply {
  int32_t status{-1};
  int32_t reason{ARCMAS_LLM_REASON_NONE};
  std::string text, error, hash;
  double latency_s{0};
  unsigned attempts{0};
  bool ok() const { return status == ARCMAS_OK; }
  bool fatal() const { return status == ARCMAS_FATAL; }
};

/** A router with one backend "b" and one caller "a". With @p plugin_key,
 *  the backend is the replay plugin given the cassette; else the router
 *  replays @p cassette for a backend of plugin @p plugin. */
class Served {
 public:
  Served(const fs::path& cassette, bool through_plugin = false, const std::string& plugin = "emulated",
         std::size_t callers = 1) {
    doc_.json = through_plugin ? json{{"llm_backends", {{"b", {{"plugin", "replay"}, {"cassette", cassette.string()}}}}}}
                               : json{{"llm_backends", {{"b", {{"plugin", plugin}}}}}};
    LlmReplay replay{cassette, json::array({{{"role", "llm:b"}, {"plugin", plugin}, {"version", "1.0"}}})};
    router_ = std::make_unique<LlmRouter>(doc_, loader_, 1, through_plugin ? nullptr : &replay);
    for (std::size_t i = 0; i < callers; ++i) callers_.push_back(router_->add_caller(LlmCallerKind::agent, "a" + std::to_string(i)));
  }
  LlmRouter& router() { return *router_; }
  Reply ask(const std::string& req, std::size_t caller = 0) {
    LlmRouter::Window w(*router_, 0);
    Reply r = ask_in_window(req, caller);
    w.close();
    return r;
  }
  Reply ask_in_window(const std::string& req, std::size_t caller) {
    arcmas_llm_reply2 reply{};
    reply.struct_size = sizeof reply;
    Reply r;
    r.status = router_->call(callers_.at(caller), "b", req, &reply);
    r.reason = reply.reason;
    r.text = reply.text;
    r.error = reply.error;
    r.hash = reply.request_hash;
    r.latency_s = reply.latency_s;
    r.attempts = reply.attempts;
    return r;
  }

 private:
  Document doc_;
  PluginLoader loader_;
  std::unique_ptr<LlmRouter> router_;
  std::vector<std::size_t> callers_;
};

fs::path cassette_file(const TempDir& tmp, const std::string& text, const std::string& name = "calls.jsonl") {
  const fs::path p = tmp.path() / name;
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

/** What the router refuses @p cassette with (replay mode, or through the plugin). */
std::string refusal(const fs::path& cassette, bool through_plugin = false) {
  try {
    Served s(cassette, through_plugin);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "<no error>";
}

}  // namespace

TEST_CASE("sha256_hex matches the FIPS test vectors") {
  CHECK(hash::sha256_hex("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  CHECK(hash::sha256_hex("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  CHECK(hash::sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq") ==
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  CHECK(hash::sha256_hex(std::string(1000, 'a')) ==
        "41edece42d63e8d9bf515a9ba6932e1c20cbc9f5a5d134645adb5db1b9737ea3");
  CHECK(hash::sha256_hex(std::string(119, 'x')) ==
        "000b48d4edf0fa7bee3c6236ecd2785baa5db4eeb8bb54341b029e0d9fa5fb0c");
}

TEST_CASE("the canonical request ignores key order, spacing and timeout_s") {
  const std::string a = R"({"b": 1, "a": {"y": [1, 2], "x": "s"}, "timeout_s": 3.5})";
  const std::string b = R"({"a":{"x":"s","y":[1,2]},"b":1})";
  CHECK(hash::canonical_request_text(a) == b);
  CHECK(hash::request_hash(a) == hash::request_hash(b));
  CHECK(hash::request_hash(a) == hash::sha256_hex(b));
  CHECK(hash::request_hash_of(json::parse(a)) == hash::request_hash(b));
  CHECK(hash::request_hash(R"({"a":1})") != hash::request_hash(R"({"a":2})"));
}

TEST_CASE("replaying, recorded answers come back in recorded order per request") {
  TempDir tmp("router-order");
  const auto r1 = request("state 1"), r2 = request("state 2");
  for (bool through_plugin : {false, true}) {
    INFO("through the plugin: " << through_plugin);
    Served s(cassette_file(tmp, line(r1, "first of 1") + line(r2, "only of 2") + "\n" + line(r1, "second of 1")),
             through_plugin);
    auto a = s.ask(r1.dump());
    CHECK(a.ok());
    CHECK(a.text == "first of 1");
    CHECK(a.attempts == 1);
    CHECK(a.hash == hash::request_hash_of(r1));
    // A different timeout_s is the same request, and so is another spacing.
    CHECK(s.ask(request("state 1", 2.5).dump()).text == "second of 1");
    CHECK(s.ask(r2.dump(2)).text == "only of 2");
  }
}

TEST_CASE("replaying, a recorded malformed answer is replayed verbatim and an error as an error") {
  TempDir tmp("router-verbatim");
  const auto r1 = request("s1"), r2 = request("s2");
  Served s(cassette_file(tmp, line(r1, R"({"mode": "ACT)") + line(r2, "", "error", "timeout: no answer within 5 s")));
  auto a = s.ask(r1.dump());
  CHECK(a.ok());
  CHECK(a.text == R"({"mode": "ACT)");
  auto b = s.ask(r2.dump());
  CHECK(b.status == ARCMAS_ERROR);
  CHECK(b.error == "timeout: no answer within 5 s");
}

TEST_CASE("replaying, a recorded error plays back with the reason its line names, over the one its text names") {
  TempDir tmp("router-reason");
  const auto r1 = request("s1"), r2 = request("s2");
  auto j = json::parse(line(r1, "", "error", "timeout: reads like a timeout"));
  j["reason"] = "http_status";
  Served s(cassette_file(tmp, j.dump() + "\n" + line(r2, "", "error", "schema: as the text says")));
  auto a = s.ask(r1.dump());
  CHECK(a.status == ARCMAS_ERROR);
  CHECK(a.reason == ARCMAS_LLM_REASON_HTTP_STATUS);
  CHECK(a.error == "timeout: reads like a timeout");
  auto b = s.ask(r2.dump());
  CHECK(b.reason == ARCMAS_LLM_REASON_SCHEMA);  // the line names none: its text does
}

TEST_CASE("replaying, a request that was never recorded is fatal and names its hash") {
  TempDir tmp("router-miss");
  Served s(cassette_file(tmp, line(request("known"), "x")));
  const auto miss = request(std::string(300, 'q'));
  auto r = s.ask(miss.dump());
  CHECK(r.fatal());
  CHECK_THAT(r.error, Catch::StartsWith("replay: no recorded answer for request " + hash::request_hash_of(miss) + ": "));
  CHECK_THAT(r.error, Catch::EndsWith(": " + std::string(200, 'q')));
}

TEST_CASE("replaying, asking once more than recorded is fatal") {
  TempDir tmp("router-once-more");
  const auto r1 = request("s");
  Served s(cassette_file(tmp, line(r1, "a")));
  CHECK(s.ask(r1.dump()).ok());
  auto r = s.ask(r1.dump());
  CHECK(r.fatal());
  CHECK_THAT(r.error, Catch::Contains(hash::request_hash_of(r1)) && Catch::Contains("all 1 recorded answers already used"));
}

TEST_CASE("replaying, concurrent callers of one window each get one of the recorded answers") {
  TempDir tmp("router-threads");
  const auto r1 = request("same");
  std::string text;
  for (int i = 0; i < 6; ++i) text += line(r1, "answer " + std::to_string(i));
  Served s(cassette_file(tmp, text), false, "emulated", 7);
  std::vector<std::string> got(6);
  {
    LlmRouter::Window w(s.router(), 0);
    std::vector<std::thread> threads;
    for (std::size_t i = 0; i < 6; ++i)
      threads.emplace_back([&, i] { got[i] = s.ask_in_window(r1.dump(), i).text; });
    for (auto& t : threads) t.join();
    CHECK(s.ask_in_window(r1.dump(), 6).fatal());
    w.close();
  }
  CHECK(std::set<std::string>(got.begin(), got.end()).size() == 6);
}

TEST_CASE("a bad cassette is refused naming its line, at the backend's cassette key through the plugin") {
  TempDir tmp("router-bad");
  CHECK_THAT(refusal(tmp.path() / "none.jsonl"), Catch::StartsWith("cannot read the cassette: "));
  CHECK_THAT(refusal(tmp.path() / "none.jsonl", true),
             Catch::StartsWith("llm_backends.b.cassette: cannot read the cassette: "));
  {
    const auto c = cassette_file(tmp, line(request("a"), "x") + "{not json\n", "two.jsonl");
    CHECK(refusal(c) == c.string() + ":2: not a JSON object (unparsable line)");
    CHECK(refusal(c, true) == "llm_backends.b.cassette: " + c.string() + ":2: not a JSON object (unparsable line)");
  }
  {
    const auto c = cassette_file(tmp, R"({"request_hash":"abc","request":{},"response":"x","status":"ok"})"
                                      "\n");
    CHECK_THAT(refusal(c), Catch::Contains(":1:") && Catch::Contains("request_hash"));
  }
  {
    json j = json::parse(line(request("a"), "x"));
    j.erase("response");
    CHECK_THAT(refusal(cassette_file(tmp, j.dump() + "\n")), Catch::Contains("\"response\""));
  }
  {
    json j = json::parse(line(request("a"), "x"));
    j["status"] = "maybe";
    CHECK_THAT(refusal(cassette_file(tmp, j.dump() + "\n")), Catch::Contains("\"status\" must be"));
  }
  CHECK_THAT(refusal(cassette_file(tmp, "\n\n")), Catch::Contains("holds no recorded calls"));
}

TEST_CASE("replaying, a recorded too_large answer is replayed as the same too_large error") {
  TempDir tmp("router-too-large");
  const auto r1 = request("s1"), r2 = request("s2");
  auto as_too_large = [](const json& req, const std::string& error) {
    auto j = json::parse(line(req, "{\"id\":\"cut", "error", error));
    j["reason"] = "too_large";
    return j.dump() + "\n";
  };
  Served s(cassette_file(tmp, as_too_large(r1, "too_large: the answer exceeds max_response_bytes (16 bytes)") +
                                  as_too_large(r2, "answer cut")));
  auto a = s.ask(r1.dump());
  CHECK(a.status == ARCMAS_ERROR);
  CHECK(a.error == "too_large: the answer exceeds max_response_bytes (16 bytes)");
  CHECK(a.text.empty());  // the cut answer is never passed on
  // A line whose error does not say so still comes back as too_large.
  auto b = s.ask(r2.dump());
  CHECK(b.status == ARCMAS_ERROR);
  CHECK(b.error == "too_large: answer cut");
}

TEST_CASE("replaying a format-2 cassette, plain or gzip, answers as the verbatim one, an unknown reference is refused") {
  TempDir tmp("router-format2");
  const std::string system(400, 's');
  auto req = [&](const std::string& state) {
    return json{{"messages", {{{"role", "system"}, {"content", system}}, {{"role", "user"}, {"content", state}}}}};
  };
  cassette::MessageTable writer;
  std::string text = cassette::header_line() + "\n";
  for (const char* state : {"state 1", "state 2"}) {
    json j = json::parse(line(req(state), std::string("answer to ") + state));
    j["request"] = writer.compact(j["request"]);
    text += j.dump() + "\n";
  }
  CHECK(text.find("content_sha256") != std::string::npos);
  Served s(cassette_file(tmp, text));
  CHECK(s.ask(req("state 2").dump()).text == "answer to state 2");
  CHECK(s.ask(req("state 1").dump()).text == "answer to state 1");

  // The same file gzip-compressed, as a run with outputs.compression=gzip writes it.
  Served gz(cassette_file(tmp, compress_text(text, Compression::gzip), "calls.jsonl.gz"));
  CHECK(gz.ask(req("state 1").dump()).text == "answer to state 1");

  // Without the line that holds the system prompt, its reference is unknown.
  const auto first = text.find('\n') + 1, second = text.find('\n', first) + 1;
  CHECK_THAT(refusal(cassette_file(tmp, text.substr(0, first) + text.substr(second), "broken.jsonl")),
             Catch::Contains("names nothing an earlier line holds"));
  CHECK_THAT(refusal(cassette_file(tmp, line(req("x"), "y") + cassette::header_line() + "\n", "late.jsonl")),
             Catch::Contains(":2: a cassette header is only allowed on the first line"));
}

TEST_CASE("replaying, the new cassette line names the backend's plugin, which answered the recorded call") {
  TempDir tmp("router-line");
  const auto r1 = request("s");
  json recorded = json::parse(line(r1, "answer"));
  recorded["plugin"] = "anthropic";
  Served s(cassette_file(tmp, recorded.dump() + "\n"), false, "anthropic");
  s.router().record_to(tmp.path() / "out.jsonl");
  CHECK(s.ask(r1.dump()).text == "answer");
  s.router().flush();
  const json written = json::parse(read_file(tmp.path() / "out.jsonl"));
  CHECK(written["plugin"] == "anthropic");
  CHECK(written["backend"] == "b");
  CHECK(written["response"] == "answer");
  CHECK(written["request_hash"] == hash::request_hash_of(r1));

  // The manifest's entry of the backend: the recorded run's, and the cassette.
  const json plugins = s.router().plugin_list();
  REQUIRE(plugins.size() == 1);
  CHECK(plugins[0]["role"] == "llm:b");
  CHECK(plugins[0]["plugin"] == "anthropic");
  CHECK(plugins[0]["version"] == "1.0");
  CHECK(plugins[0]["replayed_from"] == fs::absolute(tmp.path() / "calls.jsonl").lexically_normal().string());
}

TEST_CASE("through the replay plugin, the line names the plugin and its entry is a plugin's, not a stand-in") {
  TempDir tmp("router-plugin");
  const auto r1 = request("s");
  Served s(cassette_file(tmp, line(r1, "answer")), true);
  s.router().record_to(tmp.path() / "out.jsonl");
  CHECK(s.ask(r1.dump()).text == "answer");
  s.router().flush();
  CHECK(json::parse(read_file(tmp.path() / "out.jsonl"))["plugin"] == "replay");
  const json plugins = s.router().plugin_list();
  REQUIRE(plugins.size() == 1);
  CHECK(plugins[0]["plugin"] == "replay");
  CHECK(plugins[0].contains("sha256"));
  CHECK_FALSE(plugins[0].contains("stand_in"));
}

TEST_CASE("a backend whose plugin's schema says x-arcmas-stand-in is marked a stand-in in the plugin list") {
  Document doc;
  doc.json = {{"llm_backends", {{"m", {{"plugin", "emulated"}}}}}};
  PluginLoader loader;
  LlmRouter router(doc, loader, 1);
  const json plugins = router.plugin_list();
  REQUIRE(plugins.size() == 1);
  CHECK(plugins[0]["plugin"] == "emulated");
  CHECK(plugins[0]["stand_in"] == true);
}

TEST_CASE("resuming, the killed run's calls are answered by time and caller, a changed request refused") {
  TempDir tmp("router-resume");
  const auto r1 = request("s1"), r2 = request("s2");
  auto at = [&](const json& req, double t, const std::string& answer) {
    json j = json::parse(line(req, answer));
    j["t"] = t;
    j["agent"] = "a0";
    return j.dump() + "\n";
  };
  Document doc;
  doc.json = {{"llm_backends", {{"b", {{"plugin", "emulated"}}}}}};
  PluginLoader loader;
  LlmRouter router(doc, loader, 1);
  const std::size_t a0 = router.add_caller(LlmCallerKind::agent, "a0");
  router.serve_recorded(at(r1, 0, "recorded at 0") + at(r2, 60, "recorded at 60") + "{\"t\":120,\"agent\":\"a0\"");
  auto ask = [&](SimTime t, const json& req) {
    LlmRouter::Window w(router, t);
    arcmas_llm_reply2 reply{};
    reply.struct_size = sizeof reply;
    const int32_t status = router.call(a0, "b", req.dump(), &reply);
    const std::pair<int32_t, std::string> out{status, status == ARCMAS_OK ? reply.text : reply.error};
    w.close();
    return out;
  };
  CHECK(ask(0, r1) == std::pair<int32_t, std::string>{ARCMAS_OK, "recorded at 0"});
  const auto refused = ask(60'000'000, r1);
  CHECK(refused.first == ARCMAS_FATAL);
  CHECK_THAT(refused.second, Catch::StartsWith("resume refused: at t = 60 s the request of a0 has hash " +
                                               hash::request_hash_of(r1)));
}

TEST_CASE("a caller that does not read the hash gets none, and the cassette records it all the same") {
  // ARCMAS_LLM_CALL_HASH_UNREAD: the reply's request_hash is "" and the
  // line's is filled in by the cassette's writer thread (format 1; format 2
  // compacts the request on the router's thread, which hashes it first),
  // and the lines equal those of a caller that read it.
  TempDir tmp("router-unread");
  for (const bool deduplicate : {false, true}) {
    INFO("deduplicate " << deduplicate);
    Document doc;
    doc.json = json{{"llm_backends", {{"b", {{"plugin", "emulated"}}}}}};
    PluginLoader loader;
    LlmRouter router(doc, loader, 1);
    const std::size_t reader = router.add_caller(LlmCallerKind::agent, "a");
    const std::size_t skipper = router.add_caller(LlmCallerKind::agent, "a");
    const fs::path out = tmp.path() / (deduplicate ? "dedup.jsonl" : "plain.jsonl");
    router.record_to(out, nullptr, deduplicate);
    std::vector<std::string> hashes;
    for (int poll = 0; poll < 40; ++poll) {
      json req = request("state " + std::to_string(poll));
      req["context"] = {{"recommended_mode", "ACTIVE"}, {"alpha", poll / 40.0}, {"oscillating", false}};
      const std::string text = req.dump();
      LlmRouter::Window w(router, poll);
      for (const std::size_t caller : {reader, skipper}) {
        arcmas_llm_reply2 reply{};
        reply.struct_size = sizeof reply;
        if (caller == skipper) reply.call_flags = ARCMAS_LLM_CALL_HASH_UNREAD;
        REQUIRE(router.call(caller, "b", text, &reply) == ARCMAS_OK);
        // Deduplicating, the router needs the hash itself and hands it over anyway.
        const bool none = caller == skipper && !deduplicate;
        CHECK(std::string(reply.request_hash) == (none ? "" : hash::request_hash_of(req)));
      }
      w.close();
      hashes.push_back(hash::request_hash_of(req));
    }
    router.close_recording();
    const std::string text = read_file(out);
    std::vector<json> lines;
    for (std::size_t pos = 0, end; (end = text.find('\n', pos)) != std::string::npos; pos = end + 1)
      lines.push_back(json::parse(text.substr(pos, end - pos)));
    if (deduplicate) lines.erase(lines.begin());  // the header
    REQUIRE(lines.size() == 80);
    for (std::size_t i = 0; i < lines.size(); i += 2) {
      CHECK(lines[i]["request_hash"] == hashes[i / 2]);
      CHECK(lines[i + 1]["request_hash"] == hashes[i / 2]);
      for (json* l : {&lines[i], &lines[i + 1]}) l->erase("latency_s");
      CHECK(lines[i] == lines[i + 1]);
    }
  }
}
