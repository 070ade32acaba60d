// An exclusive advisory lock (flock(2)) on a lock file that exists only
// while it is held. The holder writes who it is into the file (pid, host,
// command line), since flock cannot tell another process that; on release
// the file is removed, then closed. A holder killed outright leaves its
// file behind, but the kernel released its lock with it: the next taker
// gets the lock at once and overwrites the stale text, which is therefore
// never reported as a live holder. Advisory: it keeps out only the
// processes that take it too. On a shared file system it is only as good
// as that file system's flock (docs/running.md says which keep it).
#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace arcmas {

class FileLock {
 public:
  /** Take the lock of @p file if no other open of it holds it; else
   *  nullopt, and @p holder (if given) gets the holder's own description,
   *  "pid P on host H: COMMAND". ConfigError if the file cannot be created
   *  or the file system refuses locks. */
  static std::optional<FileLock> try_take(const std::filesystem::path& file, std::string* holder = nullptr);
  /** Take the lock of @p file, waiting while another process holds it.
   *  ConfigError as for try_take. */
  static FileLock wait_for(const std::filesystem::path& file);

  FileLock(FileLock&& other) noexcept;
  FileLock& operator=(FileLock&& other) noexcept;
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  ~FileLock();

  const std::filesystem::path& file() const { return file_; }

 private:
  FileLock(std::filesystem::path file, int fd) : file_(std::move(file)), fd_(fd) {}
  static std::optional<FileLock> take(const std::filesystem::path& file, bool wait, std::string* holder);
  void release() noexcept;

  std::filesystem::path file_;
  int fd_{-1};
};

}  // namespace arcmas
