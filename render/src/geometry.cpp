#include "ukfpano/render/geometry.hpp"

#include <algorithm>
#include <cmath>

namespace ukfpano::render {
namespace {
constexpr float kPi = 3.14159265358979f;
/// Directions this close to the image plane are treated as behind a pinhole camera: their
/// projection would overflow float long before it could land on the frame.
constexpr float kMinForward = 1e-6f;
}  // namespace

std::optional<Projection> parseProjection(const std::string& s) {
  if (s == "equirect") return Projection::kEquirect;
  if (s == "cylindrical") return Projection::kCylindrical;
  return std::nullopt;
}
std::optional<CameraKind> parseCameraKind(const std::string& s) {
  if (s == "pinhole") return CameraKind::kPinhole;
  if (s == "equiangular") return CameraKind::kEquiangular;
  return std::nullopt;
}
std::optional<Blend> parseBlend(const std::string& s) {
  if (s == "latest") return Blend::kLatest;
  if (s == "feather") return Blend::kFeather;
  return std::nullopt;
}
const char* toString(Projection p) {
  return p == Projection::kEquirect ? "equirect" : "cylindrical";
}
const char* toString(CameraKind c) { return c == CameraKind::kPinhole ? "pinhole" : "equiangular"; }
const char* toString(Blend b) { return b == Blend::kLatest ? "latest" : "feather"; }

int naturalHeight(Projection p, int width, float lat_max_rad) {
  if (p == Projection::kEquirect) return std::max(1, width / 2);
  return std::max(1, static_cast<int>(std::lround(width * std::tan(lat_max_rad) / kPi)));
}

CameraModel defaultPinhole() { return CameraModel{}; }

CameraModel defaultEquiangular() {
  CameraModel c;
  c.kind = CameraKind::kEquiangular;
  c.fx = 320.0f / glm::radians(60.0f);
  c.fy = 240.0f / glm::radians(45.0f);
  return c;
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

std::optional<glm::vec2> projectToCamera(const CameraModel& cam, glm::vec3 d) {
  if (!(d.x > kMinForward)) return std::nullopt;
  if (cam.kind == CameraKind::kPinhole) {
    const float inv = 1.0f / d.x;
    return glm::vec2(cam.cx - cam.fx * (d.y * inv), cam.cy - cam.fy * (d.z * inv));
  }
  const float az = std::atan2(d.y, d.x);
  const float el = std::asin(std::clamp(d.z, -1.0f, 1.0f));
  return glm::vec2(cam.cx - cam.fx * az, cam.cy - cam.fy * el);
}

glm::vec3 cameraRay(const CameraModel& cam, float u, float v) {
  if (cam.kind == CameraKind::kPinhole)
    return glm::normalize(glm::vec3(1.0f, (cam.cx - u) / cam.fx, (cam.cy - v) / cam.fy));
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
