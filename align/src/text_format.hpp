#pragma once
/// Small helpers shared by the registration's messages and reports.
#include <cstdio>
#include <string>

namespace ukfpano::align::detail {

/// Radians per degree.
inline constexpr double kRad = 3.14159265358979323846 / 180.0;

/// v with `digits` decimals, for messages ("0.120 s").
inline std::string fixed(double v, int digits) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

}  // namespace ukfpano::align::detail
