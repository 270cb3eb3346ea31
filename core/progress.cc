#include "core/progress.h"

#include <unistd.h>

#include <cstdio>

#include "core/log.h"

namespace ngdf {
namespace {

std::atomic<bool> g_bar_on_screen{false};

// Clears a partly drawn bar before a log line is written.
void ClearBar() {
  if (g_bar_on_screen.exchange(false)) std::fprintf(stderr, "\r\033[K");
}

std::string FormatSeconds(double s) {
  char buf[32];
  if (s < 60)
    std::snprintf(buf, sizeof(buf), "%.0fs", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof(buf), "%dm%02ds", int(s) / 60, int(s) % 60);
  else
    std::snprintf(buf, sizeof(buf), "%dh%02dm", int(s) / 3600, (int(s) % 3600) / 60);
  return buf;
}

}  // namespace

Progress::Progress(std::string label, int64_t total)
    : label_(std::move(label)),
      total_(total),
      terminal_(isatty(STDERR_FILENO) != 0),
      enabled_(GetLogLevel() <= LogLevel::kInfo),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {
  if (terminal_) SetLogLineHook(&ClearBar);
}

Progress::~Progress() {
  Finish();
  if (terminal_) SetLogLineHook(nullptr);
}

void Progress::Tick(int64_t n) {
  count_ += n;
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_draw_).count();
  const double period = terminal_ ? 0.2 : 10.0;
  if (since < period) return;
  std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return;
  last_draw_ = now;
  Draw(false);
}

void Progress::Finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  if (enabled_ && count_ > 0) Draw(true);
}

void Progress::Draw(bool final_line) {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const int64_t done = count_.load();
  const double rate = elapsed > 0 ? done / elapsed : 0.0;
  char line[256];
  if (final_line) {
    std::snprintf(line, sizeof(line), "%s: %lld done in %s (%.1f/s)", label_.c_str(), static_cast<long long>(done),
                  FormatSeconds(elapsed).c_str(), rate);
    if (terminal_) ClearBar();
    LogMessage(LogLevel::kInfo, line);
    return;
  }
  const double eta = (total_ > 0 && rate > 0) ? (total_ - done) / rate : 0.0;
  if (terminal_) {
    const int width = 30;
    const int filled = total_ > 0 ? static_cast<int>(width * double(done) / double(total_)) : 0;
    std::string bar(static_cast<size_t>(filled), '#');
    bar.resize(width, '.');
    std::fprintf(stderr, "\r\033[K%s [%s] %lld/%lld %.1f/s ETA %s", label_.c_str(), bar.c_str(),
                 static_cast<long long>(done), static_cast<long long>(total_), rate, FormatSeconds(eta).c_str());
    std::fflush(stderr);
    g_bar_on_screen = true;
  } else {
    std::snprintf(line, sizeof(line), "%s: %lld/%lld, %.1f/s, ETA %s", label_.c_str(), static_cast<long long>(done),
                  static_cast<long long>(total_), rate, FormatSeconds(eta).c_str());
    LogMessage(LogLevel::kInfo, line);
  }
}

}  // namespace ngdf
