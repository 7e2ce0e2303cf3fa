// The one seam where OpenCV's exceptions become cadre errors (private to the camera driver).
#pragma once

#include <string_view>
#include <type_traits>
#include <utility>

#include <opencv2/core.hpp>

#include "cadre/common/error.hpp"

namespace cadre::camera::detail {

// Runs f(); a cv::Exception (or std::exception thrown inside OpenCV) becomes kInternal naming
// `what`. f returns either a plain value or void.
template <typename F>
auto opencv_call(std::string_view what, F&& f) -> Result<std::invoke_result_t<F>> {
  try {
    if constexpr (std::is_void_v<std::invoke_result_t<F>>) {
      std::forward<F>(f)();
      return {};
    } else {
      return std::forward<F>(f)();
    }
  } catch (const cv::Exception& e) {
    return fail(ErrorCode::kInternal, "OpenCV failed in {}: {}", what, e.what());
  } catch (const std::exception& e) {
    return fail(ErrorCode::kInternal, "{} failed: {}", what, e.what());
  }
}

}  // namespace cadre::camera::detail
