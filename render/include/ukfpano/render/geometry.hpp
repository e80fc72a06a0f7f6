#pragma once
/// Panorama projections and camera models: the CPU twin of shaders/geometry.glsl.
///
/// Conventions (docs/conventions.md): the camera frame is the body frame, optical axis +x,
/// image left +y, image up +z, so R_world_cam = R_world_body. Pinhole pixel (col, row) looks
/// along normalize([1, -(col - cx) / fx, -(row - cy) / fy]). Equiangular pixel (col, row) has
/// azimuth (cx - col) / fx and elevation (cy - row) / fy (fx, fy in pixels per radian).
/// Equirectangular panorama W x H: azimuth a = atan2(d_y, d_x), elevation
/// e = asin(d_z), col = (0.5 - a / 2pi) W - 0.5, row = (0.5 - e / pi) H - 0.5.
///
/// Everything here is float, written to match the shader operation for operation, so that the
/// CPU reference and the GPU agree to rounding.
#include <glm/glm.hpp>
#include <optional>
#include <string>

namespace ukfpano::render {

enum class Projection : unsigned { kEquirect = 0, kCylindrical = 1 };
enum class CameraKind : unsigned { kPinhole = 0, kEquiangular = 1 };
enum class Blend : unsigned { kLatest = 0, kFeather = 1 };

std::optional<Projection> parseProjection(const std::string& s);
std::optional<CameraKind> parseCameraKind(const std::string& s);
std::optional<Blend> parseBlend(const std::string& s);
const char* toString(Projection p);
const char* toString(CameraKind c);
const char* toString(Blend b);

/// Largest panorama side the GPU path renders in one image (lavapipe's maxImageDimension2D).
constexpr int kMaxPanoramaSide = 16384;

struct PanoramaSpec {
  int width = 2048;
  int height = 1024;
  Projection projection = Projection::kEquirect;
  /// Cylindrical only: |latitude| is clamped here (tan(latitude) is singular at the poles).
  float lat_max_rad = glm::radians(75.0f);
};

/// Height that gives square pixels at the equator: W / 2 (equirect), W tan(lat_max) / pi
/// (cylindrical).
int naturalHeight(Projection p, int width, float lat_max_rad);

struct CameraModel {
  CameraKind kind = CameraKind::kPinhole;
  int width = 320;
  int height = 240;
  /// Pinhole: focal lengths in pixels. Equiangular: pixels per radian.
  float fx = 277.128f;
  float fy = 277.128f;
  float cx = 159.5f;
  float cy = 119.5f;
};

/// The default camera (docs/conventions.md): pinhole 320 x 240, f = 160 / tan(30 deg).
CameraModel defaultPinhole();
/// The course's angle-linear model: 60 x 45 deg over 320 x 240 (angle linear in pixels).
CameraModel defaultEquiangular();

/// World direction (unit) of panorama pixel centre (col, row) of the full panorama.
glm::vec3 panoramaDirection(const PanoramaSpec& pano, float col, float row);

/// Panorama pixel coordinates (col, row; centres at integers) of world direction d.
/// Equirect only (the world images of synth are equirectangular).
glm::vec2 equirectPixel(glm::vec3 d, int width, int height);

/// Camera pixel (u = col, v = row) that sees camera-frame direction d_cam; nullopt behind the
/// camera. The frame covers u in [-0.5, w - 0.5], v in [-0.5, h - 0.5].
std::optional<glm::vec2> projectToCamera(const CameraModel& cam, glm::vec3 d_cam);

/// Unit camera-frame direction of camera pixel (u, v): the inverse of projectToCamera.
glm::vec3 cameraRay(const CameraModel& cam, float u, float v);

/// True when (u, v) lies on the frame: u in [-0.5, w - 0.5], v in [-0.5, h - 0.5].
bool insideFrame(const CameraModel& cam, glm::vec2 uv);

/// Feather weight: product of the distances to the nearest vertical and horizontal border,
/// each normalised by half the frame size; 1 at the centre, 0 on the border.
float featherWeight(const CameraModel& cam, glm::vec2 uv);

}  // namespace ukfpano::render
