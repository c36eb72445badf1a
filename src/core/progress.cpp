// Progress lines on stderr.
#include "core/progress.h"

#include <atomic>
#include <cmath>
#include <cstdio>

#include "core/detail/terminal.h"
#include "core/interrupt.h"

namespace mp::core {
namespace {
std::atomic<int> g_mode{static_cast<int>(ProgressMode::kAuto)};

bool enabled() {
  const auto mode = static_cast<ProgressMode>(g_mode.load());
  return mode != ProgressMode::kNever;
}
bool redraw_in_place() {
  const auto mode = static_cast<ProgressMode>(g_mode.load());
  return mode == ProgressMode::kAlways ||
         (mode == ProgressMode::kAuto && detail::stderr_is_terminal());
}
}  // namespace

void set_progress_mode(ProgressMode mode) { g_mode = static_cast<int>(mode); }

std::string format_duration(double seconds) {
  char buffer[64];
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  if (seconds < 60) {
    std::snprintf(buffer, sizeof buffer, "%.1fs", seconds);
  } else if (seconds < 3600) {
    const int total = static_cast<int>(std::lround(seconds));
    std::snprintf(buffer, sizeof buffer, "%dm%02ds", total / 60, total % 60);
  } else {
    const int minutes = static_cast<int>(std::lround(seconds / 60));
    std::snprintf(buffer, sizeof buffer, "%dh%02dm", minutes / 60, minutes % 60);
  }
  return buffer;
}

Progress::Progress(std::string label, int64_t total, std::string unit)
    : label_(std::move(label)), unit_(std::move(unit)), total_(total) {
  start_ = last_draw_ = std::chrono::steady_clock::now();
}

Progress::~Progress() { finish(); }

void Progress::advance(int64_t count) {
  throw_if_interrupted();
  std::lock_guard<std::mutex> lock(mutex_);
  count_ += count;
  if (!enabled() || finished_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_draw_).count();
  if (since >= (redraw_in_place() ? 0.1 : 10.0)) {
    last_draw_ = now;
    draw_locked(false);
  }
}

void Progress::set_note(const std::string& note) {
  std::lock_guard<std::mutex> lock(mutex_);
  note_ = note;
}

void Progress::finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (enabled()) draw_locked(true);
}

int64_t Progress::count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return count_;
}

double Progress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::draw_locked(bool final_line) {
  const double elapsed = elapsed_s();
  const double rate = elapsed > 0 ? static_cast<double>(count_) / elapsed : 0.0;
  char counts[96];
  if (total_ > 0) {
    std::snprintf(counts, sizeof counts, "%lld/%lld %s", static_cast<long long>(count_),
                  static_cast<long long>(total_), unit_.c_str());
  } else {
    std::snprintf(counts, sizeof counts, "%lld %s", static_cast<long long>(count_), unit_.c_str());
  }
  std::string line = label_ + ": " + counts;
  char rate_text[64];
  std::snprintf(rate_text, sizeof rate_text, ", %.1f %s/s", rate, unit_.c_str());
  line += rate_text;
  if (final_line) {
    line += ", done in " + format_duration(elapsed);
  } else if (total_ > 0 && rate > 0) {
    line += ", eta " + format_duration(static_cast<double>(total_ - count_) / rate);
  }
  if (!note_.empty()) line += ", " + note_;

  std::lock_guard<std::mutex> lock(detail::stderr_mutex());
  if (redraw_in_place()) {
    detail::clear_progress_line_locked();
    std::fputs(line.c_str(), stderr);
    if (final_line) {
      std::fputc('\n', stderr);
      detail::set_progress_line_drawn_locked(false);
    } else {
      detail::set_progress_line_drawn_locked(true);
    }
  } else {
    std::fputs(line.c_str(), stderr);
    std::fputc('\n', stderr);
  }
  std::fflush(stderr);
}

}  // namespace mp::core
