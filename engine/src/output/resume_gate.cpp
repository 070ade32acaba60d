#include "output/resume_gate.hpp"

#include <cstring>
#include <fstream>
#include <iterator>

#include <fmt/format.h>

#include "codec/output_file.hpp"
#include "output/output_compare.hpp"

namespace arcmas {

namespace fs = std::filesystem;

namespace {

std::string relative_name(const fs::path& dir, const fs::path& file) {
  // Lexical: the writers name their files under the same directory path.
  return file.lexically_normal().lexically_relative(dir.lexically_normal()).generic_string();
}

}  // namespace

ResumeGate::ResumeGate(fs::path run_dir) : dir_(std::move(run_dir)) {
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir_, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file()) continue;
    const std::string rel = relative_name(dir_, it->path());
    if (rel == "manifest.json" || rel == "metrics.json" || (rel.size() > 4 && rel.compare(rel.size() - 4, 4, ".tmp") == 0))
      continue;
    open_file(it->path());
  }
}

const ResumeGate::Prefix& ResumeGate::open_file(const fs::path& file) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::string key = relative_name(dir_, file);
  auto [it, fresh] = files_.try_emplace(key);
  if (!fresh) return it->second.prefix;
  std::error_code ec;
  if (std::filesystem::exists(file, ec)) {
    DecodedText d = read_output(file);
    it->second.prefix.kept_bytes = d.kept_bytes;
    it->second.prefix.torn_bytes = d.torn_bytes;
    it->second.prefix.text = std::move(d.text);
  }
  if (!it->second.prefix.text.empty()) ++pending_;
  return it->second.prefix;
}

std::size_t ResumeGate::verify(const fs::path& file, std::uint64_t offset, const char* data, std::size_t n) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = files_.find(relative_name(dir_, file));
  if (it == files_.end() || opened_) return 0;
  Entry& e = it->second;
  const std::string& text = e.prefix.text;
  if (offset >= text.size()) return 0;
  const std::size_t m = static_cast<std::size_t>(std::min<std::uint64_t>(n, text.size() - offset));
  const bool same = std::memcmp(text.data() + offset, data, m) == 0;
  for (std::size_t i = 0; !same && i < m; ++i) {
    if (text[offset + i] == data[i]) continue;
    const std::size_t at = static_cast<std::size_t>(offset) + i;
    const std::size_t start = at == 0 ? 0 : (text.rfind('\n', at - 1) == std::string::npos ? 0 : text.rfind('\n', at - 1) + 1);
    std::size_t line = 1;
    for (std::size_t k = 0; k < start; ++k) line += text[k] == '\n';
    const auto end = text.find('\n', start);
    const std::string recorded = text.substr(start, end - start);
    const std::string name = relative_name(dir_, file);
    const std::string t = record_time(output_name(name), recorded);
    throw ResumeMismatch(fmt::format(
        "resume refused: {}:{}:{}{}: the re-execution does not reproduce what the run wrote (the binary, a "
        "plugin or an answer changed, or the file was edited?)",
        name, line, at - start + 1, t.empty() ? "" : fmt::format(" (t = {} s)", t)));
  }
  e.verified = offset + m;
  if (e.verified == text.size() && !text.empty()) {
    if (--pending_ == 0) opened_ = true;
  }
  return m;
}

bool ResumeGate::is_open() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return opened_ || pending_ == 0;
}

std::map<std::string, std::uint64_t> ResumeGate::cuts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::map<std::string, std::uint64_t> out;
  for (const auto& [k, e] : files_)
    if (e.prefix.torn_bytes) out[k] = e.prefix.torn_bytes;
  return out;
}

std::string ResumeGate::behind() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string out;
  for (const auto& [k, e] : files_)
    if (e.verified < e.prefix.text.size())
      out += fmt::format("{}{} (reproduced {} of {} bytes)", out.empty() ? "" : ", ", k, e.verified, e.prefix.text.size());
  return out;
}

}  // namespace arcmas
