#include "ukfpano/render/detail/binning.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

namespace ukfpano::render {
namespace {

/// Added to every angular radius: covers float round-off in the shader's own directions.
constexpr double kMarginRad = 1e-3;

glm::dvec3 toDouble(glm::vec3 v) { return {v.x, v.y, v.z}; }

double angle(const glm::dvec3& a, const glm::dvec3& b) {
  return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

double wrapPi(double a) {
  while (a > std::numbers::pi) a -= 2 * std::numbers::pi;
  while (a < -std::numbers::pi) a += 2 * std::numbers::pi;
  return a;
}

struct Interval {
  double mid = 0;
  double half = 0;
};

bool isLens(const CameraModel& cam) {
  return cam.kind == CameraKind::kFisheye || cam.kind == CameraKind::kRadTan;
}

/// Lens models: border samples per frame edge. Their extremes (of the angle to an axis, of
/// the azimuth) lie on the border of a one-to-one lens; between samples they can exceed the
/// sampled ones by about one step, which is added.
constexpr int kBorderSamples = 256;

/// Rays of the frame border, in order around it (the last neighbours the first).
std::vector<glm::dvec3> borderRays(const CameraModel& cam) {
  const float w = float(cam.width), h = float(cam.height);
  std::vector<glm::dvec3> rays;
  rays.reserve(4 * kBorderSamples);
  auto add = [&](float u, float v) { rays.push_back(toDouble(cameraRay(cam, u, v))); };
  for (int i = 0; i < kBorderSamples; ++i) add(-0.5f + w * float(i) / kBorderSamples, -0.5f);
  for (int i = 0; i < kBorderSamples; ++i) add(w - 0.5f, -0.5f + h * float(i) / kBorderSamples);
  for (int i = 0; i < kBorderSamples; ++i) add(w - 0.5f - w * float(i) / kBorderSamples, h - 0.5f);
  for (int i = 0; i < kBorderSamples; ++i) add(-0.5f, h - 0.5f - h * float(i) / kBorderSamples);
  return rays;
}

/// Range [lo, hi] of angle(ray) over the border, widened by the largest step between
/// neighbouring samples and the margin.
template <typename F>
std::pair<double, double> borderRange(const std::vector<glm::dvec3>& rays, F angle_of) {
  double lo = 1e9, hi = -1e9, step = 0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const double a = angle_of(rays[i]);
    lo = std::min(lo, a);
    hi = std::max(hi, a);
    step = std::max(step, std::abs(a - angle_of(rays[(i + 1) % rays.size()])));
  }
  return {lo - step - kMarginRad, hi + step + kMarginRad};
}

/// Inward unit normals (camera frame) of a pyramid containing the frame's field of view:
/// d is on the frame only if dot(n, d) >= 0 for all four.
std::array<glm::dvec3, 4> frustumNormals(const CameraModel& cam) {
  if (isLens(cam)) {
    // Planes through the image's vertical (z) and horizontal (y) axes at the extreme border
    // azimuth atan2(y, x) and elevation atan2(z, x). Only for a frame ahead of the camera
    // (every border ray at d_x > 0, so no ray wraps around those axes) whose ranges stay
    // within 180 deg; a wider lens is bounded by its cone alone (normals 0 always pass).
    const std::vector<glm::dvec3> rays = borderRays(cam);
    const bool ahead =
        std::all_of(rays.begin(), rays.end(), [](const glm::dvec3& r) { return r.x > 0; });
    const auto [a_min, a_max] =
        borderRange(rays, [](const glm::dvec3& r) { return std::atan2(r.y, r.x); });
    const auto [e_min, e_max] =
        borderRange(rays, [](const glm::dvec3& r) { return std::atan2(r.z, r.x); });
    if (!ahead || a_max - a_min >= std::numbers::pi || e_max - e_min >= std::numbers::pi) {
      const glm::dvec3 pass(0.0);
      return {pass, pass, pass, pass};
    }
    return {glm::dvec3(std::sin(a_max), -std::cos(a_max), 0),
            glm::dvec3(-std::sin(a_min), std::cos(a_min), 0),
            glm::dvec3(std::sin(e_max), 0, -std::cos(e_max)),
            glm::dvec3(-std::sin(e_min), 0, std::cos(e_min))};
  }
  const double u_lo = -0.5, u_hi = cam.width - 0.5, v_lo = -0.5, v_hi = cam.height - 0.5;
  // Slopes dy/dx (horizontal) and dz/dx (vertical) at the frame borders.
  double y_max, y_min, z_max, z_min;
  if (cam.kind == CameraKind::kPinhole) {
    y_max = (cam.cx - u_lo) / cam.fx;
    y_min = (cam.cx - u_hi) / cam.fx;
    z_max = (cam.cy - v_lo) / cam.fy;
    z_min = (cam.cy - v_hi) / cam.fy;
  } else {
    const double az_max = (cam.cx - u_lo) / cam.fx, az_min = (cam.cx - u_hi) / cam.fx;
    const double el_max = (cam.cy - v_lo) / cam.fy, el_min = (cam.cy - v_hi) / cam.fy;
    // dz/dx = tan(el) / cos(az): largest in magnitude at the widest azimuth.
    const double widest = std::cos(std::max(std::abs(az_max), std::abs(az_min)));
    y_max = std::tan(az_max);
    y_min = std::tan(az_min);
    z_max = el_max > 0 ? std::tan(el_max) / widest : std::tan(el_max);
    z_min = el_min < 0 ? std::tan(el_min) / widest : std::tan(el_min);
  }
  return {glm::normalize(glm::dvec3(y_max, -1, 0)), glm::normalize(glm::dvec3(-y_min, 1, 0)),
          glm::normalize(glm::dvec3(z_max, 0, -1)), glm::normalize(glm::dvec3(-z_min, 0, 1))};
}

/// A cone around the frame's centre ray containing the whole frame.
std::pair<glm::dvec3, double> frameCone(const CameraModel& cam) {
  const float w = cam.width - 0.5f, h = cam.height - 0.5f;
  const glm::dvec3 axis = toDouble(cameraRay(cam, (cam.width - 1) * 0.5f, (cam.height - 1) * 0.5f));
  if (isLens(cam)) {
    // The largest angle to the axis lies on the border (the axis's antipode is off the frame).
    const auto [lo, hi] =
        borderRange(borderRays(cam), [&](const glm::dvec3& r) { return angle(axis, r); });
    return {axis, std::min(hi, std::numbers::pi)};
  }
  double r = 0;
  for (float u : {-0.5f, (cam.width - 1) * 0.5f, w})
    for (float v : {-0.5f, (cam.height - 1) * 0.5f, h})
      r = std::max(r, angle(axis, toDouble(cameraRay(cam, u, v))));
  return {axis, r + kMarginRad};
}

struct TileGeometry {
  glm::dvec3 centre;
  double radius;
  double sin_radius;
  double cos_radius;
};

}  // namespace

TileBins binFrames(const CompositeJob& job, const Region& region) {
  ensureValidGeometry(job.pano, job.camera, region);
  TileBins bins;
  bins.tiles_x = (region.width + kTileWidth - 1) / kTileWidth;
  bins.tiles_y = (region.height + kTileHeight - 1) / kTileHeight;
  const PanoramaSpec& pano = job.pano;
  auto dir = [&](int col, int row) {
    return toDouble(panoramaDirection(pano, float(col), float(row)));
  };
  auto colRange = [&](int tx) {
    const int c0 = region.x + tx * kTileWidth;
    return std::pair{c0, std::min(c0 + kTileWidth, region.x + region.width) - 1};
  };
  auto rowRange = [&](int ty) {
    const int r0 = region.y + ty * kTileHeight;
    return std::pair{r0, std::min(r0 + kTileHeight, region.y + region.height) - 1};
  };

  std::vector<TileGeometry> tiles(bins.tileCount());
  std::vector<Interval> col_azimuth(bins.tiles_x), row_latitude(bins.tiles_y);
  for (int tx = 0; tx < bins.tiles_x; ++tx) {
    const auto [c0, c1] = colRange(tx);
    const double a0 = (0.5 - (c0 + 0.5) / pano.width) * 2 * std::numbers::pi;
    const double a1 = (0.5 - (c1 + 0.5) / pano.width) * 2 * std::numbers::pi;
    col_azimuth[tx] = {0.5 * (a0 + a1), 0.5 * (a0 - a1) + kMarginRad};
  }
  for (int ty = 0; ty < bins.tiles_y; ++ty) {
    const auto [r0, r1] = rowRange(ty);
    const double e0 = std::asin(std::clamp(dir(region.x, r0).z, -1.0, 1.0));
    const double e1 = std::asin(std::clamp(dir(region.x, r1).z, -1.0, 1.0));
    row_latitude[ty] = {0.5 * (e0 + e1), 0.5 * (e0 - e1) + kMarginRad};
    for (int tx = 0; tx < bins.tiles_x; ++tx) {
      const auto [c0, c1] = colRange(tx);
      const glm::dvec3 centre = dir(c0 + (c1 - c0) / 2, r0 + (r1 - r0) / 2);
      // Bounded by its corners: distance from the centre grows monotonically along each edge
      // of a latitude-longitude rectangle (see docs/rendering.md).
      double r = 0;
      for (int c : {c0, c1})
        for (int rr : {r0, r1}) r = std::max(r, angle(centre, dir(c, rr)));
      r = std::min(r + kMarginRad, std::numbers::pi / 2);
      tiles[std::size_t(ty) * bins.tiles_x + tx] = {centre, r, std::sin(r), std::cos(r)};
    }
  }

  const auto normals_cam = frustumNormals(job.camera);
  const auto [axis_cam, frame_radius] = frameCone(job.camera);
  // Lens models also test the tile's cone against the frame's: angle(axis, centre) <= R + r,
  // i.e. dot >= cos R cos r - sin R sin r (always met when R + r reaches pi).
  const bool cone_test = isLens(job.camera);
  const double cos_frame = std::cos(frame_radius), sin_frame = std::sin(frame_radius);
  std::vector<std::vector<std::uint32_t>> lists(bins.tileCount());
  std::vector<char> col_ok(bins.tiles_x);
  for (std::size_t k = 0; k < job.size(); ++k) {
    const glm::dmat3 R(job.R_world_cam[k]);
    const glm::dvec3 axis = R * axis_cam;
    const double lat = std::asin(std::clamp(axis.z, -1.0, 1.0));
    const double az = std::atan2(axis.y, axis.x);
    const bool has_pole = std::abs(lat) + frame_radius >= std::numbers::pi / 2;
    const double az_half =
        has_pole ? std::numbers::pi : std::asin(std::sin(frame_radius) / std::cos(lat));
    for (int tx = 0; tx < bins.tiles_x; ++tx)
      col_ok[tx] =
          has_pole || std::abs(wrapPi(col_azimuth[tx].mid - az)) <= col_azimuth[tx].half + az_half;
    std::array<glm::dvec3, 4> n;
    for (int i = 0; i < 4; ++i) n[i] = R * normals_cam[i];
    for (int ty = 0; ty < bins.tiles_y; ++ty) {
      if (std::abs(row_latitude[ty].mid - lat) > row_latitude[ty].half + frame_radius) continue;
      for (int tx = 0; tx < bins.tiles_x; ++tx) {
        if (!col_ok[tx]) continue;
        const std::size_t t = std::size_t(ty) * bins.tiles_x + tx;
        const TileGeometry& g = tiles[t];
        bool hit = true;
        for (int i = 0; i < 4 && hit; ++i) hit = glm::dot(n[i], g.centre) >= -g.sin_radius;
        if (hit && cone_test && frame_radius + g.radius < std::numbers::pi)
          hit = glm::dot(axis, g.centre) >= cos_frame * g.cos_radius - sin_frame * g.sin_radius;
        if (hit) lists[t].push_back(static_cast<std::uint32_t>(k));
      }
    }
  }
  bins.offsets.reserve(lists.size() + 1);
  bins.offsets.push_back(0);
  for (const auto& l : lists) {
    bins.entries.insert(bins.entries.end(), l.begin(), l.end());
    bins.offsets.push_back(static_cast<std::uint32_t>(bins.entries.size()));
  }
  return bins;
}

std::uint64_t binnedSamples(const TileBins& bins, const Region& region) {
  std::uint64_t samples = 0;
  for (int ty = 0; ty < bins.tiles_y; ++ty)
    for (int tx = 0; tx < bins.tiles_x; ++tx) {
      const std::size_t t = std::size_t(ty) * bins.tiles_x + tx;
      const int w = std::min(kTileWidth, region.width - tx * kTileWidth);
      const int h = std::min(kTileHeight, region.height - ty * kTileHeight);
      samples += std::uint64_t(bins.offsets[t + 1] - bins.offsets[t]) * std::uint64_t(w * h);
    }
  return samples;
}

}  // namespace ukfpano::render
