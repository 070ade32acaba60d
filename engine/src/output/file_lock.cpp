#include "output/file_lock.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "base/errors.hpp"

namespace arcmas {

namespace {

namespace fs = std::filesystem;

/** This process's command line, its arguments joined by spaces, on one line. */
std::string own_command() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::string raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!raw.empty() && raw.back() == '\0') raw.pop_back();
  for (char& c : raw)
    if (c == '\0')
      c = ' ';
    else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f)
      c = '?';
  constexpr std::size_t kLongest = 400;
  if (raw.size() > kLongest) raw = raw.substr(0, kLongest) + "...";
  return raw;
}

std::string own_host() {
  char buf[256] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

/** Who this process is, as the lock file holds it: one JSON line. */
std::string own_text() {
  const nlohmann::json j = {{"pid", static_cast<long>(::getpid())}, {"host", own_host()}, {"command", own_command()}};
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

/** Whether @p pid names no process of this host any more. */
bool ended_here(long pid, const std::string& host) {
  return host == own_host() && pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
}

/** The holder's description from the lock file open on @p fd. The holder
 *  writes it just after it took the lock, so an empty or half-written file,
 *  or one that still names a holder that has ended (a killed one's text, not
 *  yet overwritten by the process that holds the lock now), is read again
 *  for a moment before it is given up on. */
std::string holder_text(int fd) {
  std::string stale;
  for (int attempt = 0; attempt < 50; ++attempt) {
    char buf[1024];
    const ssize_t n = ::pread(fd, buf, sizeof buf, 0);
    if (n > 0) {
      const auto j = nlohmann::json::parse(std::string(buf, static_cast<std::size_t>(n)), nullptr, false);
      if (j.is_object() && j.contains("pid") && j["pid"].is_number_integer()) {
        const long pid = j["pid"].get<long>();
        const std::string host = j.contains("host") && j["host"].is_string() ? j["host"].get<std::string>() : "?";
        if (!ended_here(pid, host))
          return fmt::format("pid {} on host {}: {}", pid, host,
                             j.contains("command") && j["command"].is_string() ? j["command"].get<std::string>() : "?");
        stale = fmt::format(" (its lock file still names pid {}, which has ended)", pid);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return stale.empty() ? "another process (its lock file names no holder)" : "another process" + stale;
}

}  // namespace

std::optional<FileLock> FileLock::take(const fs::path& file, bool wait, std::string* holder) {
  // The lock belongs to the file now at the path: a holder that released it
  // removed the file we may have opened, and another taker may have
  // created a new one since; then we start again with that one.
  for (int attempt = 0; attempt < 1000; ++attempt) {
    const int fd = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0)
      throw ConfigError(fmt::format("{}: cannot create the lock file: {}", file.string(), std::strerror(errno)));
    int rc;
    do rc = ::flock(fd, LOCK_EX | (wait ? 0 : LOCK_NB));
    while (rc != 0 && errno == EINTR);
    if (rc != 0) {
      const int err = errno;
      if (err == EWOULDBLOCK && !wait) {
        if (holder) *holder = holder_text(fd);
        ::close(fd);
        return std::nullopt;
      }
      ::close(fd);
      throw ConfigError(fmt::format("{}: cannot lock: {}{}", file.string(), std::strerror(err),
                                    err == ENOLCK || err == ENOSYS || err == EOPNOTSUPP
                                        ? " (the file system keeps no flock locks here; see docs/running.md)"
                                        : ""));
    }
    struct stat held {};
    struct stat now {};
    if (::fstat(fd, &held) == 0 && ::lstat(file.c_str(), &now) == 0 && held.st_dev == now.st_dev &&
        held.st_ino == now.st_ino) {
      const std::string text = own_text();
      // Best effort: without its text (a full disk) the lock still holds.
      if (::ftruncate(fd, 0) == 0) {
        [[maybe_unused]] const ssize_t w = ::pwrite(fd, text.data(), text.size(), 0);
      }
      return FileLock(file, fd);
    }
    ::close(fd);
  }
  throw ConfigError(fmt::format("{}: cannot lock: the lock file keeps being replaced", file.string()));
}

std::optional<FileLock> FileLock::try_take(const fs::path& file, std::string* holder) {
  return take(file, false, holder);
}

FileLock FileLock::wait_for(const fs::path& file) {
  return *take(file, true, nullptr);
}

FileLock::FileLock(FileLock&& other) noexcept : file_(std::move(other.file_)), fd_(other.fd_) { other.fd_ = -1; }

FileLock& FileLock::operator=(FileLock&& other) noexcept {
  if (this != &other) {
    release();
    file_ = std::move(other.file_);
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

FileLock::~FileLock() { release(); }

void FileLock::release() noexcept {
  if (fd_ < 0) return;
  // Removed while still held, so that no one takes the lock of a file that
  // is about to go; one that opened it already finds it gone and starts
  // again (see take). Only our own file: one put there by hand stays.
  struct stat held {};
  struct stat now {};
  if (::fstat(fd_, &held) == 0 && ::lstat(file_.c_str(), &now) == 0 && held.st_dev == now.st_dev &&
      held.st_ino == now.st_ino)
    ::unlink(file_.c_str());
  ::close(fd_);
  fd_ = -1;
}

}  // namespace arcmas
