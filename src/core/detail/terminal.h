// Shared stderr state between log.cpp and progress.cpp: the mutex and whether a progress line is
// currently drawn (so a log line can erase it first).
#pragma once

#include <mutex>

namespace mp::core::detail {

std::mutex& stderr_mutex();
bool stderr_is_terminal();
// Caller holds stderr_mutex(). Erases a drawn progress line, if any.
void clear_progress_line_locked();
void set_progress_line_drawn_locked(bool drawn);

}  // namespace mp::core::detail
