#include "imu_orientation.hpp"

#include <cstdio>

#include "ukfpano/align/imu_to_camera.hpp"
#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/filter/imu_to_camera.hpp"

namespace ukfpano::app {
namespace {

/// Below this confidence the estimated mapping is printed with a warning.
constexpr double kWeakConfidence = 0.5;
constexpr const char* kAxisNames[3] = {"x (optical axis)", "y (image left)", "z (image up)"};

}  // namespace

std::string imuToCamValidator(const std::string& value) {
  if (value == "auto") return "";
  const Result<Mat3> r = parseImuToCamera(value);
  return r ? "" : r.reason();
}

CLI::Option* addImuToCamOption(CLI::App& c, std::string& value) {
  return c
      .add_option("--imu-to-cam", value,
                  "IMU-to-camera rotation: an axis mapping a,b,c (camera x = a, camera y = b, "
                  "camera z = c, e.g. z,-x,-y), a quaternion qw,qx,qy,qz of q_cam_imu, or auto "
                  "(default: estimated from the gyro against the frames)")
      ->check(imuToCamValidator);
}

std::string describeImuToCam(const Mat3& R) {
  if (auto name = axisMappingName(R)) return *name;
  const Quat q(R);
  char buf[96];
  std::snprintf(buf, sizeof buf, "q_cam_imu = %.5f,%.5f,%.5f,%.5f", q.w(), q.x(), q.y(), q.z());
  return buf;
}

Mat3 orientImu(PreparedImu& imu, const std::string& option, const align::FrameDigest* frames,
               const render::CameraModel* camera, std::string* how,
               std::optional<double>* gyro_offset_s) {
  Mat3 R = Mat3::Identity();
  std::string used = "assumed";
  if (option != "auto") {
    R = parseImuToCamera(option).value();
    used = "given";
  } else if (frames && camera) {
    const Stopwatch elapsed;
    const auto r = align::estimateImuToCamera(*frames, *camera, imu.samples);
    if (!r) {
      std::fprintf(stderr,
                   "imu-to-cam: warning: not estimated (%s); taking the IMU's axes as the "
                   "camera's: give --imu-to-cam if they are not\n",
                   r.reason().c_str());
    } else {
      R = r->chosen;
      used = "estimated";
      if (gyro_offset_s) *gyro_offset_s = r->offset_s;
      if (r->mapping_fits)
        std::fprintf(stderr, "imu-to-cam: estimated %s (rotation within %.1f deg of it)",
                     describeImuToCam(r->mapping).c_str(), r->mapping_angle_deg);
      else
        std::fprintf(stderr,
                     "imu-to-cam: estimated %s (no axis mapping fits as well: the nearest, %s, "
                     "is %.1f deg from it)",
                     describeImuToCam(R).c_str(), describeImuToCam(r->mapping).c_str(),
                     r->mapping_angle_deg);
      std::fprintf(stderr,
                   ", confidence %.2f "
                   "against %s, offset %+.4f s (confidence %.2f), gyro bias %.2f %.2f %.2f "
                   "deg/s, %zu frame pairs, %.1f s\n",
                   r->confidence, describeImuToCam(r->runner_up).c_str(), r->offset_s,
                   r->offset_confidence, r->gyro_bias_rad_s(0) * 180 / M_PI,
                   r->gyro_bias_rad_s(1) * 180 / M_PI, r->gyro_bias_rad_s(2) * 180 / M_PI, r->pairs,
                   elapsed.seconds());
      std::string weak, firm;
      for (int a = 0; a < 3; ++a) {
        std::string& list = r->constrained[std::size_t(a)] ? firm : weak;
        char item[64];
        std::snprintf(item, sizeof item, "%s%s %.1f deg", list.empty() ? "" : ", ", kAxisNames[a],
                      r->axis_uncertainty_deg(a));
        list += item;
      }
      if (!weak.empty())
        std::fprintf(stderr,
                     "imu-to-cam: warning: the motion constrains camera %s but not %s (1-sigma "
                     "direction errors): %zu mappings fit alike, %s taken; give --imu-to-cam\n",
                     firm.c_str(), weak.c_str(), r->tied.size() + 1, describeImuToCam(R).c_str());
      else if (r->mapping_fits && r->confidence < kWeakConfidence)
        std::fprintf(stderr,
                     "imu-to-cam: warning: weak (confidence %.2f): %s fits almost as well; give "
                     "--imu-to-cam\n",
                     r->confidence, describeImuToCam(r->runner_up).c_str());
      // Without a static start nothing removed the gyro bias; the images just measured it.
      if (!imu.static_interval) {
        for (ImuSample& s : imu.samples) s.gyro_rad_s -= r->gyro_bias_rad_s;
        std::fprintf(stderr,
                     "imu-to-cam: no static start: the gyro bias found against the images is "
                     "removed\n");
      }
    }
  }
  if (!R.isIdentity()) rotateImu(imu, R);
  if (how) *how = used;
  return R;
}

}  // namespace ukfpano::app
