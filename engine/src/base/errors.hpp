// The errors every floor throws, and the exit class of each. Parsers throw
// KeyError with a JSON pointer into the run document; the caller that holds
// the SourceMap turns it into a ConfigError whose message already reads
// "file:line:col: key: message". A failure while running is a RunError.
#pragma once

#include <stdexcept>
#include <string>

namespace arcmas {

/** The exit code of every command; scripts and the tests rely on them. */
enum ExitCode : int {
  kComplete = 0,   // the run completed, or every file checked is valid
  kRunFailed = 1,  // the run started and failed: RunError and anything unforeseen
  kBadInput = 2,   // a file, a key or a command-line option is wrong: ConfigError
  // A check that read valid input and found it wrong (`design check` with an
  // error among its findings): the class of a run that started and failed.
  kCheckFailed = kRunFailed,
};

/** A problem with the value at @c pointer (RFC 6901, e.g. "/agents/3/plugin"). */
class KeyError : public std::runtime_error {
 public:
  KeyError(std::string pointer, const std::string& message)
      : std::runtime_error(message), pointer_(std::move(pointer)) {}
  const std::string& pointer() const { return pointer_; }

 private:
  std::string pointer_;
};

/** Bad input, fully located; the CLI prints what() and exits with code 2. */
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/** A failure while the simulation runs; the CLI exits with code 1. */
class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace arcmas
