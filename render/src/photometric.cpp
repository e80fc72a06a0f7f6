#include "ukfpano/render/photometric.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ukfpano::render {

double maxVignettingRadius(const CameraModel& cam) {
  const double half_diag2 =
      0.25 * (double(cam.width) * cam.width + double(cam.height) * cam.height);
  double r2 = 0;
  for (double u : {-0.5, cam.width - 0.5})
    for (double v : {-0.5, cam.height - 0.5}) {
      const double du = u - cam.cx, dv = v - cam.cy;
      r2 = std::max(r2, (du * du + dv * dv) / half_diag2);
    }
  return std::sqrt(r2);
}

std::optional<std::string> vignettingProblem(const CameraModel& cam, const Vignetting& v) {
  if (!std::isfinite(v.a) || !std::isfinite(v.b) || !std::isfinite(v.c))
    return "vignetting coefficients must be finite";
  // V is a cubic in s = r^2: sampling finely enough finds where it dips (its extremes are at
  // most two, and a dip narrower than the step would have to be below kMinVignetting only
  // there; the step is 1/4096 of the range).
  const double s_max = std::pow(maxVignettingRadius(cam), 2);
  constexpr int kSteps = 4096;
  for (int i = 0; i <= kSteps; ++i) {
    const double s = s_max * i / kSteps;
    const double V = 1.0 + s * (v.a + s * (v.b + s * v.c));
    if (!(V > kMinVignetting)) {
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "vignetting 1 + %g r^2 + %g r^4 + %g r^6 is %.3g at r = %.3f inside the frame "
                    "(must stay above %g up to r = %.3f, the farthest corner)",
                    double(v.a), double(v.b), double(v.c), V, std::sqrt(s), kMinVignetting,
                    std::sqrt(s_max));
      return std::string(buf);
    }
  }
  return std::nullopt;
}

bool PhotometricModel::isIdentity() const {
  return vignetting.isIdentity() &&
         std::all_of(gains.begin(), gains.end(), [](glm::vec3 g) { return g == glm::vec3(1.0f); });
}

}  // namespace ukfpano::render
