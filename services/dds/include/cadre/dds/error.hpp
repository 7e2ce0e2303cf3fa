// The one seam where Cyclone DDS return codes become cadre errors.
//
//   if (auto r = check(dds_write(writer, &sample), "dds_write(cadre/agents)"); !r) return r;
//   Result<std::int32_t> n = check_value(dds_take(...), "dds_take");   // counts and handles
//
// Every call into the Cyclone C API in cadre goes through check / check_value (or to_error), so a
// negative dds_return_t never escapes as a bare number and never crashes: it becomes
// Error{code, "<context>: <dds_strretcode> (rc N)"}. Mapping of codes (error_code_of):
//   BAD_PARAMETER -> kInvalidInput; ALREADY_DELETED, NOT_FOUND, NO_DATA -> kNotFound;
//   PRECONDITION_NOT_MET, ILLEGAL_OPERATION, IMMUTABLE_POLICY, INCONSISTENT_POLICY, UNSUPPORTED,
//   NOT_ENABLED, NOT_ALLOWED_BY_SECURITY -> kConflict; OUT_OF_RESOURCES, NOT_ENOUGH_SPACE ->
//   kTooLarge; TIMEOUT -> kIo; anything else -> kInternal.
// Thread-safety: pure functions.
#pragma once

#include <cstdint>
#include <string_view>

#include <dds/dds.h>

#include "cadre/common/error.hpp"

namespace cadre::dds {

[[nodiscard]] ErrorCode error_code_of(dds_return_t rc);
[[nodiscard]] Error to_error(dds_return_t rc, std::string_view context);

// rc >= 0 is success (the value is dropped); rc < 0 becomes the Error.
[[nodiscard]] Result<void> check(dds_return_t rc, std::string_view context);
// For calls whose non-negative result is a value (an entity handle, a sample count).
[[nodiscard]] Result<std::int32_t> check_value(dds_return_t rc, std::string_view context);

}  // namespace cadre::dds
