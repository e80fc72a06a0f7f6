#pragma once
/// Panorama projections and camera models: the CPU twin of shaders/geometry.glsl.
///
/// Conventions (docs/conventions.md): the camera frame is the body frame, optical axis +x,
/// image left +y, image up +z, so R_world_cam = R_world_body. Pinhole pixel (col, row) looks
/// along normalize([1, -(col - cx) / fx, -(row - cy) / fy]). Equiangular pixel (col, row) has
/// azimuth (cx - col) / fx and elevation (cy - row) / fy (fx, fy in pixels per radian).
/// The lens models are OpenCV's, in OpenCV's camera frame (x right, y down, z forward:
/// x_cv = -y, y_cv = -z, z_cv = x of ours): fisheye is cv::fisheye's Kannala-Brandt model
/// (theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8), theta the angle
/// off the optical axis), radtan is cv::projectPoints' radial-tangential model with
/// k1, k2, p1, p2, k3. Equirectangular panorama W x H: azimuth a = atan2(d_y, d_x), elevation
/// e = asin(d_z), col = (0.5 - a / 2pi) W - 0.5, row = (0.5 - e / pi) H - 0.5.
///
/// Everything here is float, written to match the shader operation for operation, so that the
/// CPU reference and the GPU agree to rounding.
#include <algorithm>
#include <array>
#include <cmath>
#include <glm/glm.hpp>
#include <optional>
#include <string>

namespace ukfpano::render {

namespace detail {
/// Directions this close to the image plane are treated as behind a pinhole camera: their
/// projection would overflow float long before it could land on the frame.
inline constexpr float kMinForward = 1e-6f;
/// Below this distance from the optical axis (normalised units) the lens formulas take their
/// limit on the axis instead of dividing by the distance.
inline constexpr float kMinRadius = 1e-12f;
}  // namespace detail

enum class Projection : unsigned { kEquirect = 0, kCylindrical = 1 };
/// Also shaders/geometry.glsl's kCamera specialization constant (same values).
enum class CameraKind : unsigned { kPinhole = 0, kEquiangular = 1, kFisheye = 2, kRadTan = 3 };
/// Also shaders/composite.comp's kBlend specialization constant (same values); kMultiband is
/// Burt-Adelson multi-band blending (render/multiband.hpp).
enum class Blend : unsigned { kLatest = 0, kFeather = 1, kMultiband = 2 };

std::optional<Projection> parseProjection(const std::string& s);
/// "pinhole", "equiangular", "fisheye", "radtan".
std::optional<CameraKind> parseCameraKind(const std::string& s);
/// "latest", "feather", "multiband".
std::optional<Blend> parseBlend(const std::string& s);
const char* toString(Projection p);
const char* toString(CameraKind c);
const char* toString(Blend b);

/// Largest panorama side the GPU path renders in one image (lavapipe's maxImageDimension2D).
constexpr int kMaxPanoramaSide = 16384;

/// Newton steps of cameraRay's undistortion, fixed so that the CPU and the shader run the same
/// operations; cameraModelProblem() refuses a lens for which they do not converge on the frame.
constexpr int kUndistortIterations = 10;
/// The fisheye projects directions at most this far off the optical axis (rad): just short of
/// straight behind, where the direction of the image-plane offset is undefined.
constexpr float kFisheyeMaxThetaRad = 3.13f;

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
  /// Pinhole, fisheye, radtan: focal lengths in pixels. Equiangular: pixels per radian.
  float fx = 277.128f;
  float fy = 277.128f;
  float cx = 159.5f;
  float cy = 119.5f;
  /// Distortion coefficients in OpenCV's order: fisheye k1, k2, k3, k4 (the fifth is 0);
  /// radtan k1, k2, p1, p2, k3. All 0 for pinhole and equiangular.
  std::array<float, 5> distortion = {};
  /// Where projection stops, from lensLimit(kind, distortion): fisheye the largest angle off
  /// the optical axis (rad), radtan the largest squared undistorted radius (x/z)^2 + (y/z)^2 in
  /// OpenCV's normalised coordinates; unused (0) for pinhole and equiangular.
  float limit = 0.0f;
};

/// The frames' own resolution as a panorama width: the equirect width whose pixels span at the
/// equator the angle one frame pixel spans on the optical axis, 2 pi fx (fx in px/rad there
/// for every kind), rounded to an even width. Wider panoramas hold detail no frame recorded
/// (measured against a world image, the loss is the camera's, not the stitch's); narrower ones
/// are minified (docs/rendering.md#resolution).
int nativePanoramaWidth(const CameraModel& camera);

/// The default camera (docs/conventions.md): pinhole 320 x 240, f = 160 / tan(30 deg).
CameraModel defaultPinhole();
/// The course's angle-linear model: 60 x 45 deg over 320 x 240 (angle linear in pixels).
CameraModel defaultEquiangular();

/// The end of the monotonic range of a lens, in CameraModel::limit's units: fisheye the first
/// theta where d theta_d / d theta reaches 0 (at most kFisheyeMaxThetaRad); radtan the square
/// of the first r where d (r radial(r)) / dr reaches 0, the tangential terms left out (float
/// max when it never does). Beyond it a projection would fold back onto the frame. Computed in
/// double by a scan and bisection; 0 for pinhole and equiangular.
float lensLimit(CameraKind kind, const std::array<float, 5>& distortion);

/// A fisheye or radtan model with its limit set (lensLimit); an all-zero radtan is returned as
/// the (faster, identical) pinhole.
CameraModel makeLens(CameraKind kind, int width, int height, float fx, float fy, float cx, float cy,
                     const std::array<float, 5>& distortion);

/// Why `cam` cannot be rendered, or nullopt when it can: a non-positive size, a non-finite or
/// non-positive focal length, a principal point outside the frame, non-finite coefficients,
/// a limit other than lensLimit's, or a lens that is not one-to-one over the frame (a border
/// pixel whose ray lies beyond the limit, or whose ray does not project back onto it within
/// kLensRoundTripPx: the fixed undistortion did not converge). One line, no trailing period.
std::optional<std::string> cameraModelProblem(const CameraModel& cam);
/// Border round trip that cameraModelProblem() allows (pixels).
constexpr float kLensRoundTripPx = 0.01f;

/// World direction (unit) of panorama pixel centre (col, row) of the full panorama.
glm::vec3 panoramaDirection(const PanoramaSpec& pano, float col, float row);

/// Panorama pixel coordinates (col, row; centres at integers) of world direction d.
/// Equirect only (the world images of synth are equirectangular).
glm::vec2 equirectPixel(glm::vec3 d, int width, int height);

/// Camera pixel (u = col, v = row) that sees camera-frame direction d_cam; nullopt where
/// projection stops: behind the camera (d_x <= 1e-6) for pinhole, equiangular and radtan;
/// beyond the lens limit for fisheye (theta > limit, which may be past 90 deg) and radtan. The
/// frame covers u in [-0.5, w - 0.5], v in [-0.5, h - 0.5].
/// Inline: the per-pixel inner loop of the CPU renderer, synth and the registration.
inline std::optional<glm::vec2> projectToCamera(const CameraModel& cam, glm::vec3 d) {
  using detail::kMinForward;
  using detail::kMinRadius;
  const std::array<float, 5>& k = cam.distortion;
  if (cam.kind == CameraKind::kFisheye) {
    // theta from atan2, not atan(r / d_x): valid beyond 90 deg off-axis.
    const float r = std::sqrt(d.y * d.y + d.z * d.z);
    const float theta = std::atan2(r, d.x);
    if (!(theta <= cam.limit)) return std::nullopt;
    const float t2 = theta * theta;
    const float s = (r > kMinRadius ? theta / r : 1.0f / d.x) *
                    (1.0f + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
    return glm::vec2(cam.cx - cam.fx * (s * d.y), cam.cy - cam.fy * (s * d.z));
  }
  if (!(d.x > kMinForward)) return std::nullopt;
  if (cam.kind == CameraKind::kPinhole) {
    const float inv = 1.0f / d.x;
    return glm::vec2(cam.cx - cam.fx * (d.y * inv), cam.cy - cam.fy * (d.z * inv));
  }
  if (cam.kind == CameraKind::kRadTan) {
    // OpenCV's normalised coordinates: x right (-y of ours), y down (-z of ours).
    const float inv = 1.0f / d.x;
    const float x = -(d.y * inv), y = -(d.z * inv);
    const float r2 = x * x + y * y;
    if (!(r2 <= cam.limit)) return std::nullopt;
    const float radial = 1.0f + r2 * (k[0] + r2 * (k[1] + r2 * k[4]));
    const float xy = x * y;
    const float xd = x * radial + 2.0f * k[2] * xy + k[3] * (r2 + 2.0f * x * x);
    const float yd = y * radial + k[2] * (r2 + 2.0f * y * y) + 2.0f * k[3] * xy;
    return glm::vec2(cam.cx + cam.fx * xd, cam.cy + cam.fy * yd);
  }
  const float az = std::atan2(d.y, d.x);
  const float el = std::asin(std::clamp(d.z, -1.0f, 1.0f));
  return glm::vec2(cam.cx - cam.fx * az, cam.cy - cam.fy * el);
}

/// Unit camera-frame direction of camera pixel (u, v): the inverse of projectToCamera (for
/// the lens models kUndistortIterations Newton steps, the angle clamped to the limit).
glm::vec3 cameraRay(const CameraModel& cam, float u, float v);

/// True when (u, v) lies on the frame: u in [-0.5, w - 0.5], v in [-0.5, h - 0.5].
bool insideFrame(const CameraModel& cam, glm::vec2 uv);

/// Feather weight: product of the distances to the nearest vertical and horizontal border,
/// each normalised by half the frame size; 1 at the centre, 0 on the border.
float featherWeight(const CameraModel& cam, glm::vec2 uv);

}  // namespace ukfpano::render
