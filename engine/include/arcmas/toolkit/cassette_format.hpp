/**
 * @file cassette_format.hpp
 * @brief The two formats of an LLM cassette (llm/calls.jsonl).
 *
 * Format 1 (verbatim): one JSON object per line, one line per call, each
 * holding its whole request. It has no header line.
 *
 * Format 2 (deduplicated): the first line is the header
 * {"arcmas_cassette":{"format":2,...}}; every later line is a call as in
 * format 1, except that a message of the request whose "content" is a
 * string of at least kSharedBytes bytes, and whose content an earlier line
 * of the cassette already holds, is written as {"role":...,
 * "content_sha256":"<64 hex digits>"} instead: a system prompt repeated by
 * every call is stored once. Likewise a member of the request other than
 * "messages" (an answer schema, say) whose compact JSON text is at least
 * kSharedBytes long and that an earlier line holds is left out and named in
 * the request's "shared_sha256" object, member name -> SHA-256 of that
 * text. The request hash is that of the whole request,
 * so a call hashes alike in both formats. MessageTable does the rewriting
 * both ways: a writer compacts every request in the order its lines are
 * written, a reader expands them in the order they are read, and both keep
 * the same table of contents seen.
 */
#pragma once

#include <cstddef>
#include <string>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "arcmas/toolkit/request_hash.hpp"

namespace arcmas::cassette {

/** The format a deduplicating writer writes. */
inline constexpr int kDeduplicatedFormat = 2;
/** Shorter message contents are always written whole. */
inline constexpr std::size_t kSharedBytes = 256;

/** The header line of a format-2 cassette (without its newline). */
inline std::string header_line() {
  return R"({"arcmas_cassette":{"format":2,"content_sha256":"a message content of 256 bytes or more that an earlier line holds","shared_sha256":"request members of 256 bytes or more that an earlier line holds"}})";
}

/** The format a header line announces, or 0 if @p line is no header. */
inline int header_format(const nlohmann::json& line) {
  if (!line.is_object()) return 0;
  const auto it = line.find("arcmas_cassette");
  if (it == line.end() || !it->is_object()) return 0;
  const auto f = it->find("format");
  return f != it->end() && f->is_number_integer() ? f->get<int>() : 0;
}

class MessageTable {
 public:
  /** @p request with every long content already seen replaced by its
   *  hash; the long contents not seen before are remembered. */
  nlohmann::json compact(const nlohmann::json& request) {
    nlohmann::json out = request;
    if (out.is_object()) {
      nlohmann::json shared = nlohmann::json::object();
      for (auto it = out.begin(); it != out.end();) {
        if (it.key() == "messages") {
          ++it;
          continue;
        }
        const std::string text = it->dump();
        if (text.size() < kSharedBytes) {
          ++it;
          continue;
        }
        std::string hash = llm_request::sha256_hex(text);
        if (values_.count(hash)) {
          shared[it.key()] = std::move(hash);
          it = out.erase(it);
        } else {
          values_.emplace(std::move(hash), *it);
          ++it;
        }
      }
      if (!shared.empty()) out["shared_sha256"] = std::move(shared);
    }
    for_each_message(out, [&](nlohmann::json& m) {
      const auto c = m.find("content");
      if (c == m.end() || !c->is_string() || c->get_ref<const std::string&>().size() < kSharedBytes) return;
      std::string hash = llm_request::sha256_hex(c->get_ref<const std::string&>());
      if (contents_.count(hash)) {
        m.erase(c);
        m["content_sha256"] = std::move(hash);
      } else {
        contents_.emplace(std::move(hash), c->get<std::string>());
      }
    });
    return out;
  }

  /** Undo compact() in place; false, with the hash in @p missing, when a
   *  message refers to a content no earlier line held. */
  bool expand(nlohmann::json& request, std::string& missing) {
    bool ok = true;
    if (request.is_object()) {
      nlohmann::json shared = nlohmann::json::object();
      if (const auto s = request.find("shared_sha256"); s != request.end() && s->is_object()) {
        shared = *s;
        request.erase(s);
      }
      for (auto it = request.begin(); it != request.end(); ++it) {
        if (it.key() == "messages") continue;
        const std::string text = it->dump();
        if (text.size() >= kSharedBytes) values_.emplace(llm_request::sha256_hex(text), *it);
      }
      for (const auto& [key, hash] : shared.items()) {
        const auto v = hash.is_string() ? values_.find(hash.get<std::string>()) : values_.end();
        if (v == values_.end()) {
          missing = hash.is_string() ? hash.get<std::string>() : hash.dump();
          return false;
        }
        request[key] = v->second;
      }
    }
    for_each_message(request, [&](nlohmann::json& m) {
      if (!ok) return;
      const auto ref = m.find("content_sha256");
      if (ref != m.end() && ref->is_string()) {
        const auto it = contents_.find(ref->get<std::string>());
        if (it == contents_.end()) {
          missing = ref->get<std::string>();
          ok = false;
          return;
        }
        m.erase("content_sha256");
        m["content"] = it->second;
        return;
      }
      const auto c = m.find("content");
      if (c != m.end() && c->is_string() && c->get_ref<const std::string&>().size() >= kSharedBytes)
        contents_.emplace(llm_request::sha256_hex(c->get_ref<const std::string&>()), c->get<std::string>());
    });
    return ok;
  }

 private:
  template <class F>
  static void for_each_message(nlohmann::json& request, F&& f) {
    if (!request.is_object()) return;
    const auto msgs = request.find("messages");
    if (msgs == request.end() || !msgs->is_array()) return;
    for (auto& m : *msgs)
      if (m.is_object()) f(m);
  }
  std::unordered_map<std::string, std::string> contents_;
  std::unordered_map<std::string, nlohmann::json> values_;
};

}  // namespace arcmas::cassette
