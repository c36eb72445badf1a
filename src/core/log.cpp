// stderr logging shared by all libraries; one mutex so lines from worker threads never interleave.
#include "core/log.h"

#include <atomic>
#include <cstdio>
#include <mutex>

#include "core/detail/terminal.h"

namespace mp::core {
namespace {
std::atomic<int> g_level{static_cast<int>(LogLevel::kInfo)};
}  // namespace

void set_log_level(LogLevel level) { g_level = static_cast<int>(level); }
LogLevel log_level() { return static_cast<LogLevel>(g_level.load()); }

void write_stderr_line(const std::string& line) {
  std::lock_guard<std::mutex> lock(detail::stderr_mutex());
  detail::clear_progress_line_locked();
  std::fputs(line.c_str(), stderr);
  std::fputc('\n', stderr);
  std::fflush(stderr);
}

void log_info(const std::string& message) {
  if (g_level >= static_cast<int>(LogLevel::kInfo)) write_stderr_line(message);
}
void log_warning(const std::string& message) {
  if (g_level >= static_cast<int>(LogLevel::kWarning)) write_stderr_line("warning: " + message);
}
void log_debug(const std::string& message) {
  if (g_level >= static_cast<int>(LogLevel::kDebug)) write_stderr_line("debug: " + message);
}

}  // namespace mp::core
