#include "ukfpano/render/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "ukfpano/core/ensure.hpp"

namespace ukfpano::render {
namespace {
constexpr float kPi = 3.14159265358979f;
using detail::kMinRadius;
/// Newton's step divides by at least this slope of the distortion (the slope is 0 at the
/// limit, where the step is clamped anyway).
constexpr float kMinSlope = 1e-3f;

bool isLens(CameraKind k) { return k == CameraKind::kFisheye || k == CameraKind::kRadTan; }

/// The first root of the derivative polynomial 1 + c1 s + c2 s^2 + c3 s^3 + c4 s^4 in s = x^2
/// (x from 0 to x_max, scanned in `steps` steps of x, then bisected), or nullopt.
std::optional<double> firstStationaryPoint(double c1, double c2, double c3, double c4, double x_max,
                                           int steps, double (*x_at)(int, int, double)) {
  auto slope = [&](double x) {
    const double s = x * x;
    return 1 + s * (c1 + s * (c2 + s * (c3 + s * c4)));
  };
  double lo = 0;
  for (int i = 1; i <= steps; ++i) {
    const double hi = x_at(i, steps, x_max);
    if (slope(hi) > 0) {
      lo = hi;
      continue;
    }
    double a = lo, b = hi;
    for (int k = 0; k < 60; ++k) {
      const double m = 0.5 * (a + b);
      (slope(m) > 0 ? a : b) = m;
    }
    return a;
  }
  return std::nullopt;
}

/// Largest float not above x.
float floatBelow(double x) {
  float f = float(x);
  if (double(f) > x) f = std::nextafter(f, 0.0f);
  return f;
}

std::string pixelText(float u, float v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "(%.1f, %.1f)", double(u), double(v));
  return buf;
}

}  // namespace

std::optional<Projection> parseProjection(const std::string& s) {
  if (s == "equirect") return Projection::kEquirect;
  if (s == "cylindrical") return Projection::kCylindrical;
  return std::nullopt;
}
std::optional<CameraKind> parseCameraKind(const std::string& s) {
  if (s == "pinhole") return CameraKind::kPinhole;
  if (s == "equiangular") return CameraKind::kEquiangular;
  if (s == "fisheye") return CameraKind::kFisheye;
  if (s == "radtan") return CameraKind::kRadTan;
  return std::nullopt;
}
std::optional<Blend> parseBlend(const std::string& s) {
  if (s == "latest") return Blend::kLatest;
  if (s == "feather") return Blend::kFeather;
  if (s == "multiband") return Blend::kMultiband;
  return std::nullopt;
}
const char* toString(Projection p) {
  return p == Projection::kEquirect ? "equirect" : "cylindrical";
}
const char* toString(CameraKind c) {
  switch (c) {
    case CameraKind::kPinhole:
      return "pinhole";
    case CameraKind::kEquiangular:
      return "equiangular";
    case CameraKind::kFisheye:
      return "fisheye";
    case CameraKind::kRadTan:
      return "radtan";
  }
  return "?";
}
const char* toString(Blend b) {
  switch (b) {
    case Blend::kLatest:
      return "latest";
    case Blend::kFeather:
      return "feather";
    case Blend::kMultiband:
      return "multiband";
  }
  return "?";
}

int naturalHeight(Projection p, int width, float lat_max_rad) {
  if (p == Projection::kEquirect) return std::max(1, width / 2);
  return std::max(1, static_cast<int>(std::lround(width * std::tan(lat_max_rad) / kPi)));
}

int nativePanoramaWidth(const CameraModel& camera) {
  UKFPANO_ENSURE(camera.fx > 0.0f);
  return 2 * std::max(1, static_cast<int>(std::lround(kPi * double(camera.fx))));
}

CameraModel defaultPinhole() { return CameraModel{}; }

CameraModel defaultEquiangular() {
  CameraModel c;
  c.kind = CameraKind::kEquiangular;
  c.fx = 320.0f / glm::radians(60.0f);
  c.fy = 240.0f / glm::radians(45.0f);
  return c;
}

float lensLimit(CameraKind kind, const std::array<float, 5>& k) {
  if (kind == CameraKind::kFisheye) {
    // d theta_d / d theta = 1 + 3 k1 t^2 + 5 k2 t^4 + 7 k3 t^6 + 9 k4 t^8, scanned in theta.
    const auto root =
        firstStationaryPoint(3.0 * k[0], 5.0 * k[1], 7.0 * k[2], 9.0 * k[3], kFisheyeMaxThetaRad,
                             3130, [](int i, int n, double x_max) { return x_max * i / n; });
    return floatBelow(std::min(root.value_or(kFisheyeMaxThetaRad), double(kFisheyeMaxThetaRad)));
  }
  if (kind == CameraKind::kRadTan) {
    // d (r radial) / dr = 1 + 3 k1 r^2 + 5 k2 r^4 + 7 k3 r^6, scanned in the angle atan(r) up
    // to 89.9 deg in steps of 0.01 deg.
    const auto root = firstStationaryPoint(
        3.0 * k[0], 5.0 * k[1], 7.0 * k[4], 0.0, 89.9, 8990, [](int i, int n, double deg_max) {
          return std::tan(deg_max * i / n * 3.14159265358979323846 / 180.0);
        });
    if (!root) return std::numeric_limits<float>::max();
    return floatBelow(*root * *root);
  }
  return 0.0f;
}

CameraModel makeLens(CameraKind kind, int width, int height, float fx, float fy, float cx, float cy,
                     const std::array<float, 5>& distortion) {
  UKFPANO_ENSURE(isLens(kind));
  CameraModel c;
  c.kind = kind;
  c.width = width;
  c.height = height;
  c.fx = fx;
  c.fy = fy;
  c.cx = cx;
  c.cy = cy;
  c.distortion = distortion;
  if (kind == CameraKind::kFisheye) c.distortion[4] = 0.0f;
  if (kind == CameraKind::kRadTan &&
      std::all_of(distortion.begin(), distortion.end(), [](float v) { return v == 0.0f; })) {
    c.kind = CameraKind::kPinhole;
    return c;
  }
  c.limit = lensLimit(c.kind, c.distortion);
  return c;
}

std::optional<std::string> cameraModelProblem(const CameraModel& cam) {
  const float w = float(cam.width), h = float(cam.height);
  if (cam.width <= 0 || cam.height <= 0) return "the frame size is not positive";
  if (!(std::isfinite(cam.fx) && std::isfinite(cam.fy) && cam.fx > 0 && cam.fy > 0))
    return "focal lengths must be finite and positive (fx " + std::to_string(cam.fx) + ", fy " +
           std::to_string(cam.fy) + ")";
  if (!(cam.cx >= -0.5f && cam.cx <= w - 0.5f && cam.cy >= -0.5f && cam.cy <= h - 0.5f))
    return "the principal point (" + std::to_string(cam.cx) + ", " + std::to_string(cam.cy) +
           ") lies outside the " + std::to_string(cam.width) + " x " + std::to_string(cam.height) +
           " frame";
  for (float k : cam.distortion)
    if (!std::isfinite(k)) return "a distortion coefficient is not finite";
  if (!isLens(cam.kind)) {
    if (std::any_of(cam.distortion.begin(), cam.distortion.end(),
                    [](float k) { return k != 0.0f; }))
      return std::string("the ") + toString(cam.kind) + " model has no distortion coefficients";
    return std::nullopt;
  }
  if (cam.limit != lensLimit(cam.kind, cam.distortion))
    return "the lens limit is not the end of its monotonic range (makeLens sets it)";
  // Border pixels (the extremes of a monotonic lens lie there), corners included, and a
  // coarse interior grid.
  constexpr int kEdge = 64, kGrid = 9;
  std::vector<glm::vec2> pixels;
  for (int i = 0; i <= kEdge; ++i) {
    const float s = float(i) / kEdge;
    const float u = -0.5f + s * w, v = -0.5f + s * h;
    pixels.insert(pixels.end(), {{u, -0.5f}, {u, h - 0.5f}, {-0.5f, v}, {w - 0.5f, v}});
  }
  for (int i = 0; i <= kGrid; ++i)
    for (int j = 0; j <= kGrid; ++j)
      pixels.emplace_back(-0.5f + w * float(i) / kGrid, -0.5f + h * float(j) / kGrid);
  pixels.emplace_back(cam.cx, cam.cy);
  const std::string range =
      cam.kind == CameraKind::kFisheye
          ? "theta_d(theta) is monotonic up to " +
                std::to_string(int(std::lround(glm::degrees(cam.limit)))) + " deg off-axis"
          : (cam.limit == std::numeric_limits<float>::max()
                 ? std::string("r_d(r) is monotonic everywhere")
                 : "r_d(r) is monotonic up to " +
                       std::to_string(
                           int(std::lround(glm::degrees(std::atan(std::sqrt(cam.limit)))))) +
                       " deg off-axis");
  for (const glm::vec2 p : pixels) {
    const glm::vec3 ray = cameraRay(cam, p.x, p.y);
    const auto uv = projectToCamera(cam, ray);
    if (!uv || !(glm::length(*uv - p) <= kLensRoundTripPx))
      return std::string("the ") + toString(cam.kind) + " lens is not one-to-one over the " +
             std::to_string(cam.width) + " x " + std::to_string(cam.height) + " frame: pixel " +
             pixelText(p.x, p.y) + " lies beyond its monotonic range (" + range + ")";
  }
  return std::nullopt;
}

glm::vec3 panoramaDirection(const PanoramaSpec& pano, float col, float row) {
  const float a = (0.5f - (col + 0.5f) / static_cast<float>(pano.width)) * (2.0f * kPi);
  const float s = 0.5f - (row + 0.5f) / static_cast<float>(pano.height);
  const float e = pano.projection == Projection::kEquirect
                      ? s * kPi
                      : std::atan(s * (2.0f * std::tan(pano.lat_max_rad)));
  const float ce = std::cos(e);
  return {ce * std::cos(a), ce * std::sin(a), std::sin(e)};
}

glm::vec2 equirectPixel(glm::vec3 d, int width, int height) {
  const float a = std::atan2(d.y, d.x);
  const float e = std::asin(std::clamp(d.z, -1.0f, 1.0f));
  return {(0.5f - a / (2.0f * kPi)) * static_cast<float>(width) - 0.5f,
          (0.5f - e / kPi) * static_cast<float>(height) - 0.5f};
}

glm::vec3 cameraRay(const CameraModel& cam, float u, float v) {
  const std::array<float, 5>& k = cam.distortion;
  if (cam.kind == CameraKind::kPinhole)
    return glm::normalize(glm::vec3(1.0f, (cam.cx - u) / cam.fx, (cam.cy - v) / cam.fy));
  if (cam.kind == CameraKind::kFisheye) {
    // Newton on theta_d(theta) = |(a, b)| from theta = theta_d, clamped to [0, limit].
    const float a = (cam.cx - u) / cam.fx;
    const float b = (cam.cy - v) / cam.fy;
    const float rd = std::sqrt(a * a + b * b);
    float theta = std::min(rd, cam.limit);
    for (int i = 0; i < kUndistortIterations; ++i) {
      const float t2 = theta * theta;
      const float f = theta * (1.0f + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3])))) - rd;
      const float df =
          1.0f + t2 * (3.0f * k[0] + t2 * (5.0f * k[1] + t2 * (7.0f * k[2] + t2 * (9.0f * k[3]))));
      theta = std::min(std::max(theta - f / std::max(df, kMinSlope), 0.0f), cam.limit);
    }
    const float s = rd > kMinRadius ? std::sin(theta) / rd : 1.0f;
    return {std::cos(theta), s * a, s * b};
  }
  if (cam.kind == CameraKind::kRadTan) {
    // Newton on the 2-D distortion from the distorted point (OpenCV's normalised coordinates).
    const float xd = (u - cam.cx) / cam.fx;
    const float yd = (v - cam.cy) / cam.fy;
    float x = xd, y = yd;
    for (int i = 0; i < kUndistortIterations; ++i) {
      const float r2 = x * x + y * y;
      const float radial = 1.0f + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
      const float dradial = k[0] + r2 * (2.0f * k[1] + r2 * (3.0f * k[4]));  // d radial / d r2
      const float xy = x * y;
      const float ex = x * radial + 2.0f * k[2] * xy + k[3] * (r2 + 2.0f * x * x) - xd;
      const float ey = y * radial + k[2] * (r2 + 2.0f * y * y) + 2.0f * k[3] * xy - yd;
      const float jxx = radial + 2.0f * x * x * dradial + 2.0f * k[2] * y + 6.0f * k[3] * x;
      const float jxy = 2.0f * xy * dradial + 2.0f * k[2] * x + 2.0f * k[3] * y;
      const float jyy = radial + 2.0f * y * y * dradial + 6.0f * k[2] * y + 2.0f * k[3] * x;
      const float det = jxx * jyy - jxy * jxy;
      x = x - (jyy * ex - jxy * ey) / det;
      y = y - (jxx * ey - jxy * ex) / det;
    }
    return glm::normalize(glm::vec3(1.0f, -x, -y));
  }
  const float az = (cam.cx - u) / cam.fx;
  const float el = (cam.cy - v) / cam.fy;
  const float ce = std::cos(el);
  return {ce * std::cos(az), ce * std::sin(az), std::sin(el)};
}

bool insideFrame(const CameraModel& cam, glm::vec2 uv) {
  return uv.x >= -0.5f && uv.x <= static_cast<float>(cam.width) - 0.5f && uv.y >= -0.5f &&
         uv.y <= static_cast<float>(cam.height) - 0.5f;
}

float featherWeight(const CameraModel& cam, glm::vec2 uv) {
  const float w = static_cast<float>(cam.width);
  const float h = static_cast<float>(cam.height);
  const float wu = std::min(uv.x + 0.5f, w - 0.5f - uv.x) / (0.5f * w);
  const float wv = std::min(uv.y + 0.5f, h - 0.5f - uv.y) / (0.5f * h);
  return std::max(wu, 0.0f) * std::max(wv, 0.0f);
}

}  // namespace ukfpano::render
