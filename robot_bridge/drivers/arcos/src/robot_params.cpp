#include "cadre/arcos/robot_params.hpp"

#include <cctype>

namespace cadre::arcos {

Result<RobotParams> params_for_subtype(std::string_view subtype) {
  std::string lower;
  for (char c : subtype) lower.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  RobotParams p;
  p.subtype = lower;
  if (lower == "p3at") {
    p.dist_conv = 0.465;
    return p;
  }
  if (lower == "p3at-sh") return p;
  if (lower.starts_with("p3at")) {
    p.guessed = true;
    return p;
  }
  return fail(ErrorCode::kNotFound, "arcos: no parameters for robot subtype '{}' (known: p3at, p3at-sh)", subtype);
}

}  // namespace cadre::arcos
