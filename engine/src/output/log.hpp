// The host's log: one spdlog logger on stderr for every line the engine
// writes while it works (what plugins report through the host callback,
// progress, warnings). Plugins never see spdlog; they log through the host.
//
// Lines read "[warning] <text>", "[error] <text>", "[debug] <text>", and
// "[arcmas] <text>" for information (progress, for instance).
#pragma once

#include <spdlog/fwd.h>

namespace arcmas {

/** The least severe messages shown. */
enum class LogLevel {
  debug,    // everything
  info,     // the default: information, warnings and errors
  warning,  // warnings and errors only
};

spdlog::logger& host_logger();

void set_log_level(LogLevel level);

}  // namespace arcmas
