#include "output/log.hpp"

#include <memory>

#include <spdlog/logger.h>
#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_sinks.h>

namespace arcmas {

namespace {

// The tag in brackets: the level's name, except that information carries
// the program's name, as the progress lines always have.
class TagFlag final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm&, spdlog::memory_buf_t& dest) override {
    const auto name = msg.level == spdlog::level::info ? spdlog::string_view_t("arcmas")
                                                       : spdlog::level::to_string_view(msg.level);
    dest.append(name.data(), name.data() + name.size());
  }
  std::unique_ptr<custom_flag_formatter> clone() const override { return std::make_unique<TagFlag>(); }
};

std::shared_ptr<spdlog::logger> make_logger() {
  // Plain stderr, no colours: the lines end up in files and test output as
  // often as on a terminal. The _mt sink: plugins may log from worker threads.
  auto logger = std::make_shared<spdlog::logger>("arcmas", std::make_shared<spdlog::sinks::stderr_sink_mt>());
  auto formatter = std::make_unique<spdlog::pattern_formatter>();
  formatter->add_flag<TagFlag>('*').set_pattern("[%*] %v");
  logger->set_formatter(std::move(formatter));
  logger->set_level(spdlog::level::info);
  return logger;
}

}  // namespace

spdlog::logger& host_logger() {
  static const std::shared_ptr<spdlog::logger> logger = make_logger();
  return *logger;
}

void set_log_level(LogLevel level) {
  switch (level) {
    case LogLevel::debug:
      host_logger().set_level(spdlog::level::debug);
      break;
    case LogLevel::info:
      host_logger().set_level(spdlog::level::info);
      break;
    case LogLevel::warning:
      host_logger().set_level(spdlog::level::warn);
      break;
  }
}

}  // namespace arcmas
