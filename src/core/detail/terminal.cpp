// stderr terminal state.
#include "core/detail/terminal.h"

#include <unistd.h>

#include <cstdio>

namespace mp::core::detail {
namespace {
bool g_line_drawn = false;
}  // namespace

std::mutex& stderr_mutex() {
  static std::mutex mutex;
  return mutex;
}

bool stderr_is_terminal() {
  static const bool is_tty = isatty(STDERR_FILENO) == 1;
  return is_tty;
}

void clear_progress_line_locked() {
  if (g_line_drawn) {
    std::fputs("\r\033[K", stderr);
    g_line_drawn = false;
  }
}

void set_progress_line_drawn_locked(bool drawn) { g_line_drawn = drawn; }

}  // namespace mp::core::detail
