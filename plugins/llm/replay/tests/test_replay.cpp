#include <catch2/catch.hpp>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

#include "replay.hpp"
#include "replay_schema.hpp"
#include "arcmas/toolkit/cassette_format.hpp"
#include "arcmas/toolkit/request_hash.hpp"
#include "codec/compression.hpp"

using arcmas::plugins::ReplayBackend;
using nlohmann::json;
namespace sdk = arcmas::sdk;
namespace fs = std::filesystem;
namespace hash = arcmas::llm_request;

extern "C" const arcmas_plugin_descriptor* arcmas_plugin_entry(void);

namespace {

/** A cassette file in a fresh temporary folder, removed afterwards. */
class Cassette {
 public:
  explicit Cassette(const std::string& text) {
    static std::atomic<int> counter{0};
    dir_ = fs::temp_directory_path() /
           ("arcmas_replay_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::create_directories(dir_);
    path_ = dir_ / "calls.jsonl";
    std::ofstream(path_) << text;
  }
  ~Cassette() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path() const { return path_.string(); }

 private:
  fs::path dir_, path_;
};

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

ReplayBackend make(const std::string& path) {
  sdk::Host host(nullptr);
  return ReplayBackend(sdk::Params(json{{"cassette", path}}), sdk::Context(json::object()), host);
}

std::string param_error(const std::string& path) {
  try {
    make(path);
  } catch (const sdk::ParamError& e) {
    CHECK(e.key() == "cassette");
    return e.what();
  }
  return "<no error>";
}

}  // namespace

TEST_CASE("sha256_hex matches the FIPS test vectors") {
  CHECK(hash::sha256_hex("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  CHECK(hash::sha256_hex("abc") ==
        "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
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

TEST_CASE("recorded answers come back in recorded order per request") {
  const auto r1 = request("state 1"), r2 = request("state 2");
  Cassette c(line(r1, "first of 1") + line(r2, "only of 2") + "\n" + line(r1, "second of 1"));
  auto backend = make(c.path());
  CHECK(backend.size() == 3);

  auto a = backend.complete(r1.dump());
  CHECK(a.ok);
  CHECK(a.text == "first of 1");
  CHECK(a.attempts == 1);
  // A different timeout_s is the same request.
  auto b = backend.complete(request("state 1", 2.5).dump());
  CHECK(b.text == "second of 1");
  auto d = backend.complete(r2.dump(2));
  CHECK(d.text == "only of 2");
}

TEST_CASE("a recorded malformed answer is replayed verbatim") {
  const auto r1 = request("s");
  Cassette c(line(r1, R"({"mode": "ACT)"));
  auto r = make(c.path()).complete(r1.dump());
  CHECK(r.ok);
  CHECK(r.text == R"({"mode": "ACT)");
}

TEST_CASE("a recorded error is replayed as an error, not a fatal one") {
  const auto r1 = request("s");
  Cassette c(line(r1, "", "error", "timeout: no answer within 5 s"));
  auto r = make(c.path()).complete(r1.dump());
  CHECK_FALSE(r.ok);
  CHECK_FALSE(r.fatal);
  CHECK(r.error == "timeout: no answer within 5 s");
  CHECK(r.reason == sdk::llm::kTimeout);  // the line names none: its text does
}

TEST_CASE("a recorded error plays back with the reason its line names, over the one its text names") {
  const auto r1 = request("s1"), r2 = request("s2");
  auto j = json::parse(line(r1, "", "error", "timeout: reads like a timeout"));
  j["reason"] = "http_status";
  Cassette c(j.dump() + "\n" + line(r2, "", "error", "schema: as the text says"));
  auto backend = make(c.path());
  auto a = backend.complete(r1.dump());
  CHECK(a.reason == sdk::llm::kHttpStatus);
  CHECK(a.error == "timeout: reads like a timeout");
  CHECK(backend.complete(r2.dump()).reason == sdk::llm::kSchema);
}

TEST_CASE("a request that was never recorded is fatal and names its hash") {
  Cassette c(line(request("known"), "x"));
  auto backend = make(c.path());
  const std::string state(300, 'q');
  const auto miss = request(state);
  auto r = backend.complete(miss.dump());
  CHECK_FALSE(r.ok);
  CHECK(r.fatal);
  const std::string h = hash::request_hash_of(miss);
  CHECK_THAT(r.error, Catch::StartsWith("replay: no recorded answer for request " + h + ": "));
  CHECK_THAT(r.error, Catch::EndsWith(": " + std::string(200, 'q')));
}

TEST_CASE("asking once more than recorded is fatal") {
  const auto r1 = request("s");
  Cassette c(line(r1, "a"));
  auto backend = make(c.path());
  CHECK(backend.complete(r1.dump()).ok);
  auto r = backend.complete(r1.dump());
  CHECK(r.fatal);
  CHECK_THAT(r.error, Catch::Contains(hash::request_hash_of(r1)) &&
                          Catch::Contains("already used"));
}

TEST_CASE("concurrent callers each get one of the recorded answers") {
  const auto r1 = request("same");
  std::string text;
  for (int i = 0; i < 6; ++i) text += line(r1, "answer " + std::to_string(i));
  Cassette c(text);
  auto backend = make(c.path());
  std::vector<std::string> got(6);
  std::vector<std::thread> threads;
  for (int i = 0; i < 6; ++i)
    threads.emplace_back([&, i] { got[static_cast<std::size_t>(i)] = backend.complete(r1.dump()).text; });
  for (auto& t : threads) t.join();
  CHECK(std::set<std::string>(got.begin(), got.end()).size() == 6);
  CHECK(backend.complete(r1.dump()).fatal);
}

TEST_CASE("a bad cassette is a ParamError on cassette naming the line") {
  CHECK_THAT(param_error("/nonexistent/calls.jsonl"), Catch::Contains("cannot read"));
  {
    Cassette c(line(request("a"), "x") + "{not json\n");
    CHECK_THAT(param_error(c.path()), Catch::Contains(c.path() + ":2:") &&
                                          Catch::Contains("unparsable"));
  }
  {
    Cassette c(R"({"request_hash":"abc","request":{},"response":"x","status":"ok"})" "\n");
    CHECK_THAT(param_error(c.path()), Catch::Contains(":1:") && Catch::Contains("request_hash"));
  }
  {
    json j = json::parse(line(request("a"), "x"));
    j.erase("response");
    Cassette c(j.dump() + "\n");
    CHECK_THAT(param_error(c.path()), Catch::Contains("response"));
  }
  {
    json j = json::parse(line(request("a"), "x"));
    j["status"] = "maybe";
    Cassette c(j.dump() + "\n");
    CHECK_THAT(param_error(c.path()), Catch::Contains("status"));
  }
  {
    Cassette c("\n\n");
    CHECK_THAT(param_error(c.path()), Catch::Contains("no recorded calls"));
  }
}

TEST_CASE("a miss is reported as ARCMAS_FATAL through the C descriptor") {
  const auto r1 = request("s");
  Cassette c(line(r1, "recorded"));
  const auto* d = arcmas_plugin_entry();
  REQUIRE(d->kind == ARCMAS_KIND_LLM);
  const std::string params = json{{"cassette", c.path()}}.dump();
  void* inst = d->create(nullptr, params.c_str(), "{}");
  REQUIRE(inst);
  const auto* vt = static_cast<const arcmas_llm_vtable*>(d->vtable);
  arcmas_llm_reply reply{};
  const std::string hit = r1.dump(), miss = request("t").dump();
  CHECK(vt->complete(inst, hit.c_str(), &reply) == ARCMAS_OK);
  CHECK(std::string(reply.text) == "recorded");
  CHECK(vt->complete(inst, miss.c_str(), &reply) == ARCMAS_FATAL);
  CHECK_THAT(std::string(reply.error), Catch::StartsWith("replay: no recorded answer"));
  d->destroy(inst);
}

TEST_CASE("the parameter schema is a strict draft-07 object with described keys") {
  const json s = json::parse(replay_param_schema);
  CHECK(s["$schema"] == "http://json-schema.org/draft-07/schema#");
  CHECK(s["additionalProperties"] == false);
  for (const auto& [k, v] : s["properties"].items()) CHECK(v.contains("description"));
}

TEST_CASE("a recorded too_large answer is replayed as the same too_large error") {
  const auto r1 = request("s1"), r2 = request("s2");
  auto as_too_large = [](const json& req, const std::string& error) {
    auto j = json::parse(line(req, "{\"id\":\"cut", "error", error));
    j["reason"] = "too_large";
    return j.dump() + "\n";
  };
  Cassette c(as_too_large(r1, "too_large: the answer exceeds max_response_bytes (16 bytes)") +
             as_too_large(r2, "answer cut"));
  auto backend = make(c.path());
  auto a = backend.complete(r1.dump());
  CHECK_FALSE(a.ok);
  CHECK_FALSE(a.fatal);
  CHECK(a.error == "too_large: the answer exceeds max_response_bytes (16 bytes)");
  CHECK(a.text.empty());  // the cut answer is never passed on
  // A line whose error does not say so still comes back as too_large.
  auto b = backend.complete(r2.dump());
  CHECK_FALSE(b.ok);
  CHECK(b.error == "too_large: answer cut");
  CHECK(b.reason == sdk::llm::kTooLarge);
}

TEST_CASE("a format-2 cassette, plain or gzip, answers as the verbatim one, an unknown reference is refused") {
  const std::string system(400, 's');
  auto req = [&](const std::string& state) {
    return json{{"messages", {{{"role", "system"}, {"content", system}}, {{"role", "user"}, {"content", state}}}}};
  };
  arcmas::cassette::MessageTable writer;
  std::string text = arcmas::cassette::header_line() + "\n";
  for (const char* state : {"state 1", "state 2"}) {
    json j = json::parse(line(req(state), std::string("answer to ") + state));
    j["request"] = writer.compact(j["request"]);
    text += j.dump() + "\n";
  }
  CHECK(text.find("content_sha256") != std::string::npos);
  Cassette c(text);
  auto backend = make(c.path());
  CHECK(backend.size() == 2);
  CHECK(backend.complete(req("state 2").dump()).text == "answer to state 2");
  CHECK(backend.complete(req("state 1").dump()).text == "answer to state 1");

  // The same file gzip-compressed, as a run with outputs.compression=gzip writes it.
  const std::string member = arcmas::compress_text(text, arcmas::Compression::gzip);
  Cassette packed("");
  const std::string gz = packed.path() + ".gz";
  std::ofstream(gz, std::ios::binary) << member;
  auto from_gz = make(gz);
  CHECK(from_gz.complete(req("state 1").dump()).text == "answer to state 1");

  // Without the line that holds the system prompt, its reference is unknown.
  const auto first = text.find('\n') + 1, second = text.find('\n', first) + 1;
  Cassette broken(text.substr(0, first) + text.substr(second));
  CHECK_THAT(param_error(broken.path()), Catch::Contains("names nothing an earlier line holds"));
  Cassette late(line(req("x"), "y") + arcmas::cassette::header_line() + "\n");
  CHECK_THAT(param_error(late.path()), Catch::Contains("only allowed on the first line"));
}
