// The loaders, as the CLI reads its inputs (docs/conventions.md for the formats): arrays out,
// io::InputError (ukfpano.InputError) with the CLI's message for a bad file.
#include <nanobind/stl/filesystem.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include "arrays.hpp"
#include "bindings.hpp"
#include "ukfpano/io/csv.hpp"
#include "ukfpano/io/gpmf.hpp"
#include "ukfpano/io/imu_formats.hpp"
#include "ukfpano/io/mat_loader.hpp"
#include "ukfpano/media/frame_source.hpp"

namespace ukfpano::python {
namespace {

using Path = std::filesystem::path;

nb::ndarray<nb::numpy, double> timeArray(std::vector<double>&& t) {
  const std::size_t n = t.size();
  return ownedArray<double, double>(std::move(t), {n});
}

nb::ndarray<nb::numpy, bool> validArray(const std::vector<bool>& valid) {
  nb::ndarray<nb::numpy, bool> a = newArray<bool>({valid.size()});
  for (std::size_t i = 0; i < valid.size(); ++i) a.data()[i] = valid[i];
  return a;
}

/// (t, gyro_rad_s, accel_g) of a log in physical units.
nb::tuple imuArrays(ImuLog&& log) {
  const std::size_t n = log.size();
  std::vector<double> t(n);
  nb::ndarray<nb::numpy, double> gyro = newArray<double>({n, 3}), accel = newArray<double>({n, 3});
  for (std::size_t i = 0; i < n; ++i) {
    t[i] = log[i].t;
    for (int k = 0; k < 3; ++k) {
      gyro.data()[3 * i + k] = log[i].gyro_rad_s(k);
      accel.data()[3 * i + k] = log[i].accel_g(k);
    }
  }
  return nb::make_tuple(timeArray(std::move(t)), gyro, accel);
}

template <ImuLog (*load)(const Path&)>
nb::tuple loadPhysical(const Path& path) {
  ImuLog log;
  {
    nb::gil_scoped_release unlocked;
    log = load(path);
  }
  return imuArrays(std::move(log));
}

}  // namespace

void bindIo(nb::module_& m) {
  m.def(
      "load_ese650_imu",
      [](const Path& path) {
        RawImuLog raw;
        {
          nb::gil_scoped_release unlocked;
          raw = io::loadEse650Imu(path);
        }
        const std::size_t n = raw.size();
        nb::ndarray<nb::numpy, double> gyro = newArray<double>({n, 3}),
                                       accel = newArray<double>({n, 3});
        for (std::size_t i = 0; i < n; ++i)
          for (int k = 0; k < 3; ++k) {
            accel.data()[3 * i + k] = raw.counts[i](kAx + k);
            gyro.data()[3 * i + k] = raw.counts[i](kWx + k);
          }
        return nb::make_tuple(timeArray(std::move(raw.t)), gyro, accel);
      },
      nb::sig("def load_ese650_imu(path: str | os.PathLike) -> "
              "tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], "
              "numpy.typing.NDArray[numpy.float64]]"),
      nb::arg("path"),
      "ESE650 imuRawN.mat: (t (N,) s, gyro (N, 3) raw counts Wx Wy Wz, accel (N, 3) raw "
      "counts Ax Ay Az), for estimate(..., calibration=...).");
  m.def(
      "load_imu", &loadPhysical<io::loadImuAnyFormat>,
      nb::sig("def load_imu(path: str | os.PathLike) -> tuple[numpy.typing.NDArray[numpy.float64], "
              "numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]"),
      nb::arg("path"),
      "Any IMU log in physical units (CSV, Gyroflow .gcsv, EuRoC imu0/data.csv, GoPro MP4), "
      "detected as `--imu` does: (t (N,) s, gyro (N, 3) rad/s, accel (N, 3) g).");
  m.def(
      "load_imu_csv", &loadPhysical<io::loadImuCsv>,
      nb::sig(
          "def load_imu_csv(path: str | os.PathLike) -> tuple[numpy.typing.NDArray[numpy.float64], "
          "numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]"),
      nb::arg("path"), "CSV t,gx,gy,gz,ax,ay,az (rad/s, m/s^2): (t, gyro rad/s, accel g).");
  m.def("load_gcsv", &loadPhysical<io::loadGyroflowGcsv>,
        nb::sig(
            "def load_gcsv(path: str | os.PathLike) -> tuple[numpy.typing.NDArray[numpy.float64], "
            "numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]"),
        nb::arg("path"),
        "Gyroflow .gcsv: (t, gyro rad/s, accel g) in the camera axes of its orientation.");
  m.def("load_euroc_imu", &loadPhysical<io::loadEurocImuCsv>,
        nb::sig("def load_euroc_imu(path: str | os.PathLike) -> "
                "tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], "
                "numpy.typing.NDArray[numpy.float64]]"),
        nb::arg("path"), "EuRoC/ASL imu0/data.csv: (t, gyro rad/s, accel g) in the sensor frame.");
  m.def("load_gopro_imu", &loadPhysical<io::loadGoproImu>,
        nb::sig("def load_gopro_imu(path: str | os.PathLike) -> "
                "tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64], "
                "numpy.typing.NDArray[numpy.float64]]"),
        nb::arg("path"), "GoPro MP4 GPMF telemetry: (t on the MP4 timeline, gyro rad/s, accel g).");
  m.def(
      "load_vicon",
      [](const Path& path) {
        std::vector<FaultInterval> faults;
        RotationLog log;
        {
          nb::gil_scoped_release unlocked;
          log = io::loadViconChecked(path, faults);
        }
        const nb::ndarray<nb::numpy, double> q = quatArray(log.q_world_body);
        return nb::make_tuple(timeArray(std::move(log.t)), q, validArray(log.valid),
                              faultList(faults));
      },
      nb::arg("path"),
      "ESE650 viconRotN.mat: (t (N,) s, q_world_body (N, 4) w, x, y, z, valid (N,) bool, "
      "faults): NaN frames, non-rotations and marker swaps are invalid, as in the CLI.");
  m.def(
      "load_rotations",
      [](const Path& path) {
        RotationLog log;
        {
          nb::gil_scoped_release unlocked;
          log = io::loadRotationCsv(path);
        }
        const nb::ndarray<nb::numpy, double> q = quatArray(log.q_world_body);
        return nb::make_tuple(timeArray(std::move(log.t)), q);
      },
      nb::arg("path"),
      "Orientation CSV t,qw,qx,qy,qz as `ukfpano estimate --out` writes it: (t, q_world_body).");
  m.def(
      "load_camera",
      [](const Path& path) {
        FrameStack frames;
        {
          nb::gil_scoped_release unlocked;
          frames = media::loadFrames(path);
        }
        const std::size_t k = frames.count(), h = std::size_t(frames.height),
                          w = std::size_t(frames.width);
        nb::ndarray<nb::numpy, std::uint8_t> pixels =
            ownedArray<std::uint8_t, std::uint8_t>(std::move(frames.rgba), {k, h, w, 4});
        return nb::make_tuple(pixels, timeArray(std::move(frames.ts)));
      },
      nb::arg("path"),
      "Camera frames (camN.mat, a video, or an image folder with times.csv): (frames (K, H, W, "
      "4) uint8 RGBA, ts (K,) s on the camera clock).");
}

}  // namespace ukfpano::python
