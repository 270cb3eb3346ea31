#include "core/error.h"

namespace ngdf::detail {

void ThrowCheckFailure(const char* expr, const char* file, int line, const std::string& msg) {
  std::ostringstream out;
  out << "internal check failed: " << expr << " (" << file << ":" << line << ")";
  if (!msg.empty()) out << ": " << msg;
  throw Error(out.str());
}

}  // namespace ngdf::detail
