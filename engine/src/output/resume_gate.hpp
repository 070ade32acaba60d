// Resuming a killed run by deterministic re-execution: the run is executed
// again from t = 0 and every output file is reopened through this gate.
// What a file's writer produces is first checked, byte for byte, against
// what the killed run left on disk (up to its last newline; a torn last
// line is cut); only when every file has caught up with its recorded
// prefix does the gate open, and from then on new lines are appended.
// Until it opens nothing on disk changes, so a refused resume (the first
// difference, e.g. after the binary or a plugin changed) leaves the run
// as it was.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>

namespace arcmas {

/** A regenerated output that is not what the killed run wrote. */
class ResumeMismatch : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ResumeGate {
 public:
  /** @p run_dir: the killed run's directory. Every output file in it
   *  (all but manifest.json) is registered now, so the gate cannot open
   *  before each of them has been reproduced. */
  explicit ResumeGate(std::filesystem::path run_dir);

  /** What @p file held up to its last newline (decoded, for a compressed
   *  file), how many of the file's bytes hold that, and how many bytes of
   *  a torn last line or member follow (empty for a file the run had not
   *  written). */
  struct Prefix {
    std::string text;
    std::uint64_t kept_bytes{0};
    std::uint64_t torn_bytes{0};
  };
  const Prefix& open_file(const std::filesystem::path& file);

  /** Check @p n bytes a writer produced for @p file at @p offset against
   *  the recorded prefix; returns how many of them it covered (the rest
   *  are new). ResumeMismatch naming file, line, column and time. */
  std::size_t verify(const std::filesystem::path& file, std::uint64_t offset, const char* data, std::size_t n);

  /** True once every registered file has been reproduced in full. */
  bool is_open() const;

  /** Every file's torn tail, relative path -> bytes, found at open_file. */
  std::map<std::string, std::uint64_t> cuts() const;

  /** Files not yet reproduced in full ("" if none), for the message when
   *  the re-execution ends before the recorded run did. */
  std::string behind() const;

 private:
  struct Entry {
    Prefix prefix;
    std::uint64_t verified{0};
  };
  std::filesystem::path dir_;
  mutable std::mutex mutex_;
  std::map<std::string, Entry> files_;
  std::size_t pending_{0};  // files not yet reproduced in full
  bool opened_{false};
};

}  // namespace arcmas
