// Levelled logging to stderr, safe from many threads. Use the LOG_* helpers, never bare printf.
#pragma once

#include <sstream>
#include <string>

namespace ngdf {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarning = 2, kError = 3, kQuiet = 4 };

void SetLogLevel(LogLevel level);
LogLevel GetLogLevel();
// Parses "debug", "info", "warning", "error" or "quiet"; throws InputError otherwise.
LogLevel ParseLogLevel(const std::string& name);
void LogMessage(LogLevel level, const std::string& message);

// Called by the progress reporter so that a log line does not land in the middle of a bar.
void SetLogLineHook(void (*before_line)());

}  // namespace ngdf

#define NGDF_LOG_AT(level, expr)                                              \
  do {                                                                        \
    if (static_cast<int>(level) >= static_cast<int>(::ngdf::GetLogLevel())) { \
      std::ostringstream ngdf_log_stream_;                                    \
      ngdf_log_stream_ << expr;                                               \
      ::ngdf::LogMessage(level, ngdf_log_stream_.str());                      \
    }                                                                         \
  } while (0)

#define LOG_DEBUG(expr) NGDF_LOG_AT(::ngdf::LogLevel::kDebug, expr)
#define LOG_INFO(expr) NGDF_LOG_AT(::ngdf::LogLevel::kInfo, expr)
#define LOG_WARNING(expr) NGDF_LOG_AT(::ngdf::LogLevel::kWarning, expr)
#define LOG_ERROR(expr) NGDF_LOG_AT(::ngdf::LogLevel::kError, expr)
