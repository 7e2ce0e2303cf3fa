#include "cadre/common/error.hpp"

namespace cadre {

std::string_view to_string(ErrorCode code) {
  switch (code) {
    case ErrorCode::kInvalidInput: return "invalid input";
    case ErrorCode::kNotFound: return "not found";
    case ErrorCode::kConflict: return "conflict";
    case ErrorCode::kInfeasible: return "infeasible";
    case ErrorCode::kTooLarge: return "too large";
    case ErrorCode::kIo: return "i/o error";
    case ErrorCode::kInternal: return "internal error";
  }
  return "unknown error";
}

void contract_violation(const char* expr, const char* file, int line) {
  std::fprintf(stderr, "cadre: broken invariant '%s' at %s:%d\n", expr, file, line);
  std::abort();
}

}  // namespace cadre
