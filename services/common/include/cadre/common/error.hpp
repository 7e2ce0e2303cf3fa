// cadre::Error and cadre::Result<T>: expected failures as values.
//
//   Result<Goal> find(GoalId id) {
//     if (!known(id)) return fail(ErrorCode::kNotFound, "no goal {}", id.value());
//     ...
//   }
//   auto r = find(id); if (!r) log(r.error().message);
//
// Result is std::expected (C++23, libstdc++ 12). Broken invariants are CADRE_EXPECTS, not errors.
// Thread-safety: plain values.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <expected>
#include <string>
#include <string_view>
#include <utility>

#include <fmt/format.h>

namespace cadre {

enum class ErrorCode {
  kInvalidInput,   // malformed or semantically wrong input (config, sample, command)
  kNotFound,       // a name or id that does not exist
  kConflict,       // a request that contradicts the current state
  kInfeasible,     // no solution satisfies the constraints
  kTooLarge,       // input beyond a documented size limit
  kIo,             // operating-system or file failure
  kInternal,       // a foreign library failed unexpectedly
};

[[nodiscard]] std::string_view to_string(ErrorCode code);

struct Error {
  ErrorCode code = ErrorCode::kInternal;
  std::string message;
};

template <typename T>
using Result = std::expected<T, Error>;

// `return fail(ErrorCode::kNotFound, "agent {} unknown", id);`
template <typename... Args>
[[nodiscard]] std::unexpected<Error> fail(ErrorCode code, fmt::format_string<Args...> f, Args&&... args) {
  return std::unexpected(Error{code, fmt::format(f, std::forward<Args>(args)...)});
}

[[noreturn]] void contract_violation(const char* expr, const char* file, int line);

}  // namespace cadre

// A broken invariant is a bug: report it and abort, in every build type.
#define CADRE_EXPECTS(cond) \
  ((cond) ? static_cast<void>(0) : ::cadre::contract_violation(#cond, __FILE__, __LINE__))
