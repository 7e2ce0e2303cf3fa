#include "cadre/dds/error.hpp"

#include <string>

#include <fmt/format.h>

namespace cadre::dds {

ErrorCode error_code_of(dds_return_t rc) {
  switch (rc) {
    case DDS_RETCODE_BAD_PARAMETER:
      return ErrorCode::kInvalidInput;
    case DDS_RETCODE_ALREADY_DELETED:
    case DDS_RETCODE_NOT_FOUND:
    case DDS_RETCODE_NO_DATA:
      return ErrorCode::kNotFound;
    case DDS_RETCODE_PRECONDITION_NOT_MET:
    case DDS_RETCODE_ILLEGAL_OPERATION:
    case DDS_RETCODE_IMMUTABLE_POLICY:
    case DDS_RETCODE_INCONSISTENT_POLICY:
    case DDS_RETCODE_UNSUPPORTED:
    case DDS_RETCODE_NOT_ENABLED:
    case DDS_RETCODE_NOT_ALLOWED_BY_SECURITY:
      return ErrorCode::kConflict;
    case DDS_RETCODE_OUT_OF_RESOURCES:
    case DDS_RETCODE_NOT_ENOUGH_SPACE:
      return ErrorCode::kTooLarge;
    case DDS_RETCODE_TIMEOUT:
      return ErrorCode::kIo;
    default:
      return ErrorCode::kInternal;
  }
}

Error to_error(dds_return_t rc, std::string_view context) {
  return Error{error_code_of(rc), fmt::format("{}: {} (rc {})", context, dds_strretcode(rc), rc)};
}

Result<void> check(dds_return_t rc, std::string_view context) {
  if (rc >= 0) return {};
  return std::unexpected(to_error(rc, context));
}

Result<std::int32_t> check_value(dds_return_t rc, std::string_view context) {
  if (rc >= 0) return rc;
  return std::unexpected(to_error(rc, context));
}

}  // namespace cadre::dds
