// The filter: Calibration, FilterParams, OrientationFilter (per sample) and estimate (batch:
// the CLI's `estimate` path, prepareImu or prepareCalibratedImu then runFilter).
#include <nanobind/eigen/dense.h>
#include <nanobind/stl/filesystem.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <cmath>
#include <string>

#include "arrays.hpp"
#include "bindings.hpp"
#include "ukfpano/filter/calibration.hpp"
#include "ukfpano/filter/estimator.hpp"
#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/filter/filter_params.hpp"
#include "ukfpano/filter/orientation_filter.hpp"
#include "ukfpano/filter/prepare.hpp"
#include "ukfpano/io/json_io.hpp"

namespace ukfpano::python {
namespace {

FilterMode parseMode(const std::string& mode) {
  if (mode == "ukf") return FilterMode::kUkf;
  if (mode == "predict") return FilterMode::kPredict;
  throw nb::value_error(("mode: must be 'ukf' or 'predict', got '" + mode + "'").c_str());
}

const FilterParamField& paramField(const std::string& key) {
  for (const FilterParamField& f : kFilterParamFields)
    if (key == f.key) return f;
  throw nb::type_error(("FilterParams has no parameter '" + key + "'").c_str());
}

/// Sets one parameter with the JSON reader's ranges (io::filterParamsFromJson).
void setParam(FilterParams& p, const FilterParamField& f, nb::handle value) {
  if (!f.number) {
    p.*f.flag = nb::cast<bool>(value);
    return;
  }
  const double v = nb::cast<double>(value);
  const bool ok =
      std::isfinite(v) && (f.range == FilterParamField::Range::kPositive ? v > 0 : v >= 0);
  if (!ok)
    throw nb::value_error(
        (std::string(f.key) + ": must be " +
         (f.range == FilterParamField::Range::kPositive ? "positive" : "non-negative") +
         " and finite, got " + std::to_string(v))
            .c_str());
  p.*f.number = v;
}

nb::dict paramsDict(const FilterParams& p) {
  nb::dict d;
  for (const FilterParamField& f : kFilterParamFields) {
    if (f.number)
      d[f.key] = p.*f.number;
    else
      d[f.key] = p.*f.flag;
  }
  return d;
}

nb::ndarray<nb::numpy, double> vec3Array(const Vec3& v) {
  nb::ndarray<nb::numpy, double> a = newArray<double>({3});
  for (int k = 0; k < 3; ++k) a.data()[k] = v(k);
  return a;
}

Vec3 vec3Arg(nb::handle obj, const char* name) {
  const InArray<double> a = asArray<double>(obj, name, {3}, "");
  return {a.data()[0], a.data()[1], a.data()[2]};
}

/// A Calibration, a path to a calibration JSON, or None.
std::optional<Calibration> calibrationArg(nb::handle obj) {
  if (obj.is_none()) return std::nullopt;
  if (nb::isinstance<Calibration>(obj)) return nb::cast<Calibration>(obj);
  const auto path = nb::cast<std::filesystem::path>(obj);
  return io::calibrationFromJson(io::readJsonFile(path), path.string());
}

FilterParams paramsArg(nb::handle obj) {
  if (obj.is_none()) return {};
  if (nb::isinstance<FilterParams>(obj)) return nb::cast<FilterParams>(obj);
  const auto path = nb::cast<std::filesystem::path>(obj);
  return io::filterParamsFromJson(io::readJsonFile(path), path.string());
}

/// The recording of estimate(): raw counts through the calibration, or physical units.
PreparedImu prepareArrays(nb::handle t, nb::handle gyro, nb::handle accel,
                          const std::optional<Calibration>& calibration) {
  const InArray<double> ta = asArray<double>(t, "t", {-1}, "N");
  const InArray<double> ga = asArray<double>(gyro, "gyro", {-1, 3}, "N");
  const InArray<double> aa = asArray<double>(accel, "accel", {-1, 3}, "N");
  const std::size_t n = ta.shape(0);
  requireRows("gyro", ga.shape(0), "t", n);
  requireRows("accel", aa.shape(0), "t", n);
  // As the CLI's loadImu: a recording needs two samples (one interval).
  if (n < 2) throw nb::value_error("t: needs at least 2 samples");
  for (std::size_t i = 1; i < n; ++i)
    if (!(ta.data()[i] > ta.data()[i - 1]))
      throw nb::value_error(
          ("t: times must increase strictly (row " + std::to_string(i) + ")").c_str());
  const double *tp = ta.data(), *gp = ga.data(), *ap = aa.data();
  nb::gil_scoped_release unlocked;
  if (calibration) {
    RawImuLog raw;
    raw.t.assign(tp, tp + n);
    raw.counts.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      raw.counts[i] << ap[3 * i], ap[3 * i + 1], ap[3 * i + 2], gp[3 * i], gp[3 * i + 1],
          gp[3 * i + 2];
    return prepareImu(raw, *calibration);
  }
  ImuLog log(n);
  for (std::size_t i = 0; i < n; ++i)
    log[i] = {tp[i],
              {gp[3 * i], gp[3 * i + 1], gp[3 * i + 2]},
              {ap[3 * i], ap[3 * i + 1], ap[3 * i + 2]}};
  return prepareCalibratedImu(log);
}

/// runFilter's result as (q_world_body (N, 4), attitude_covariance (N, 3, 3)).
nb::tuple filterRun(const PreparedImu& imu, nb::handle params, bool smooth,
                    const std::string& mode) {
  const FilterParams p = paramsArg(params);
  const FilterMode m = parseMode(mode);
  FilterResult r;
  {
    nb::gil_scoped_release unlocked;
    r = runFilter(imu, p, m, smooth ? Smoothing::kRts : Smoothing::kOff);
  }
  const std::size_t n = r.t.size();
  // Mat3 is column-major: element (r, c) of sample i is at 9 i + r + 3 c.
  return nb::make_tuple(
      quatArray(r.q_world_body),
      ownedArray<double, Mat3>(std::move(r.attitude_covariance), {n, 3, 3}, {9, 1, 3}));
}

nb::tuple estimate(nb::handle t, nb::handle gyro, nb::handle accel, nb::handle calibration,
                   nb::handle params, bool smooth, const std::string& mode) {
  const std::optional<Calibration> cal = calibrationArg(calibration);
  // Bad options are refused before the work.
  static_cast<void>(paramsArg(params));
  static_cast<void>(parseMode(mode));
  return filterRun(prepareArrays(t, gyro, accel, cal), params, smooth, mode);
}

nb::dict metricsDict(const Metrics& m) {
  nb::dict d;
  d["geodesic_mean_deg"] = m.geodesic_mean_deg;
  d["geodesic_rms_deg"] = m.geodesic_rms_deg;
  d["geodesic_max_deg"] = m.geodesic_max_deg;
  d["roll_rms_deg"] = m.roll_rms_deg;
  d["pitch_rms_deg"] = m.pitch_rms_deg;
  d["yaw_rms_deg"] = m.yaw_rms_deg;
  d["tilt_mean_deg"] = m.tilt_mean_deg;
  d["tilt_rms_deg"] = m.tilt_rms_deg;
  d["heading_mean_deg"] = m.heading_mean_deg;
  d["heading_rms_deg"] = m.heading_rms_deg;
  d["heading_offset_deg"] = m.heading_offset_deg;
  d["frames_evaluated"] = m.frames_evaluated;
  d["frames_skipped"] = m.frames_skipped;
  d["gimbal_frames"] = m.gimbal_frames;
  return d;
}

}  // namespace

void bindFilter(nb::module_& m) {
  nb::class_<Calibration>(m, "Calibration",
                          "IMU calibration of raw ESE650 counts (docs/filter.md#calibration): "
                          "accel_g = accel_matrix counts + accel_offset_g, gyro_rad_s = "
                          "gyro_matrix (counts - bias); the bias is re-measured on each "
                          "recording's static start, gyro_bias_counts is its fallback.")
      .def(nb::init<>())
      .def_static("shipped", &Calibration::shipped,
                  "The shipped calibration, learned on ESE650 sets 1-9 (data/calibration.json).")
      .def_static("datasheet", &Calibration::datasheet, "The datasheet starting point.")
      .def_static(
          "from_json",
          [](const std::filesystem::path& path) {
            return io::calibrationFromJson(io::readJsonFile(path), path.string());
          },
          nb::arg("path"), "A calibration JSON as `ukfpano calibrate` writes it.")
      .def_rw("accel_matrix", &Calibration::accel_matrix, "3 x 3, g per count")
      .def_rw("accel_offset_g", &Calibration::accel_offset_g, "3, g")
      .def_rw("gyro_matrix", &Calibration::gyro_matrix, "3 x 3, rad/s per count")
      .def_rw("gyro_bias_counts", &Calibration::gyro_bias_counts, "3, counts")
      .def_rw("vicon_lag_s", &Calibration::vicon_lag_s, "t_vicon = t_imu + vicon_lag_s (s)")
      .def_rw("method", &Calibration::method);

  nb::class_<FilterParams> params(
      m, "FilterParams",
      "The filter's noise and fault-handling parameters (docs/filter.md); FilterParams() is "
      "the shipped, tuned set, keyword arguments override single parameters.");
  params
      .def("__init__",
           [](FilterParams* p, const nb::kwargs& overrides) {
             new (p) FilterParams();
             for (auto [key, value] : overrides) setParam(*p, paramField(text(key)), value);
           })
      .def_static(
          "from_json",
          [](const std::filesystem::path& path) {
            return io::filterParamsFromJson(io::readJsonFile(path), path.string());
          },
          nb::arg("path"), "A parameter JSON as `ukfpano tune` writes it.")
      .def("to_dict", &paramsDict, "Every parameter by its JSON key.")
      .def("__repr__", [](const FilterParams& p) {
        return "FilterParams(" + text(nb::repr(paramsDict(p))) + ")";
      });
  for (const FilterParamField& f : kFilterParamFields) {
    const FilterParamField* field = &f;
    params.def_prop_rw(
        f.key,
        [field](const FilterParams& p) -> nb::object {
          return field->number ? nb::cast(p.*field->number) : nb::cast(p.*field->flag);
        },
        [field](FilterParams& p, nb::handle v) { setParam(p, *field, v); });
  }

  nb::class_<OrientationEstimate>(m, "OrientationEstimate", "The filter's state after a sample.")
      .def_ro("t", &OrientationEstimate::t, "s, the last accepted sample's time")
      .def_prop_ro(
          "q_world_body",
          [](const OrientationEstimate& e) {
            nb::ndarray<nb::numpy, double> q = newArray<double>({4});
            q.data()[0] = e.q_world_body.w();
            q.data()[1] = e.q_world_body.x();
            q.data()[2] = e.q_world_body.y();
            q.data()[3] = e.q_world_body.z();
            return q;
          },
          nb::rv_policy::move, "(4,) w, x, y, z: rotates body vectors into the world frame")
      .def_prop_ro(
          "gyro_bias_rad_s",
          [](const OrientationEstimate& e) { return vec3Array(e.gyro_bias_rad_s); },
          nb::rv_policy::move, "(3,) rad/s, zero unless FilterParams.bias_state")
      .def_ro("attitude_covariance", &OrientationEstimate::attitude_covariance,
              "(3, 3) rad^2 of the body-frame rotation vector")
      .def_prop_ro(
          "step", [](const OrientationEstimate& e) { return std::string(stepName(e.step)); },
          "what update() did: initialised, updated, predicted, reset or skipped");

  nb::class_<OrientationFilter>(
      m, "OrientationFilter",
      "Streaming quaternion UKF: one calibrated sample in (t in s, gyro in rad/s, specific "
      "force in g, body frame), the orientation and its covariance out. For a recording, "
      "estimate() runs it in C++ (per-sample Python loops are slow).")
      .def(
          "__init__",
          [](OrientationFilter* f, nb::handle params, const std::string& mode) {
            new (f) OrientationFilter(paramsArg(params), parseMode(mode));
          },
          nb::arg("params").none() = nb::none(), nb::arg("mode") = "ukf")
      .def(
          "initialize",
          [](OrientationFilter& f, double t, nb::handle q) {
            const InArray<double> a = asArray<double>(q, "q_world_body", {4}, "");
            const Quat qi(a.data()[0], a.data()[1], a.data()[2], a.data()[3]);
            if (!(qi.norm() > 1e-9) || !std::isfinite(qi.norm()))
              throw nb::value_error("q_world_body: not a rotation (zero or not finite)");
            f.initialize(t, qi.normalized());
          },
          nb::arg("t"), nb::arg("q_world_body"),
          "Start from a known attitude (w, x, y, z) instead of the first sample's gravity.")
      .def(
          "update",
          [](OrientationFilter& f, double t, nb::handle gyro, nb::handle accel,
             std::uint8_t faults) {
            return f.update(t, vec3Arg(gyro, "gyro"), vec3Arg(accel, "accel"), faults);
          },
          nb::arg("t"), nb::arg("gyro"), nb::arg("accel"), nb::arg("faults") = 0,
          "One sample, gyro (rad/s) and accel (g) the values at t; each interval turns by the "
          "mean of its two gyro samples. faults: bit c marks channel c (ax, ay, az, wx, wy, wz) "
          "unusable.")
      .def_prop_ro("initialized", &OrientationFilter::initialized)
      .def_prop_ro("estimate", &OrientationFilter::estimate)
      .def_prop_ro("updates", &OrientationFilter::updates)
      .def_prop_ro("rejected", &OrientationFilter::rejected)
      .def_prop_ro("resets", &OrientationFilter::resets)
      .def_prop_ro("skipped", &OrientationFilter::skipped);

  nb::class_<PreparedImu>(m, "PreparedImu",
                          "A recording ready for the filter (prepare_imu): calibrated samples, "
                          "the static start, the gyro bias removed and the stuck channels found.")
      .def("__len__", [](const PreparedImu& p) { return p.samples.size(); })
      .def_prop_ro(
          "static_interval",
          [](const PreparedImu& p) -> nb::object {
            if (!p.static_interval) return nb::none();
            return nb::make_tuple(p.static_interval->t_start, p.static_interval->t_end);
          },
          "(t_start, t_end) s of the static start, or None")
      .def_prop_ro(
          "faults", [](const PreparedImu& p) { return faultList(p.faults); },
          "the stuck-channel intervals found (dicts, as load_vicon's faults)");

  m.def(
      "prepare_imu",
      [](nb::handle t, nb::handle gyro, nb::handle accel, nb::handle calibration) {
        return prepareArrays(t, gyro, accel, calibrationArg(calibration));
      },
      nb::sig("def prepare_imu(t: numpy.typing.ArrayLike, gyro: numpy.typing.ArrayLike, accel: "
              "numpy.typing.ArrayLike, *, calibration: Calibration | str | os.PathLike | None = "
              "None) -> PreparedImu"),
      nb::arg("t"), nb::arg("gyro"), nb::arg("accel"), nb::kw_only(),
      nb::arg("calibration").none() = nb::none(),
      "The first half of estimate(): the recording as the CLI prepares it (same arguments).");
  m.def("run_filter", &filterRun,
        nb::sig("def run_filter(imu: PreparedImu, *, params: FilterParams | str | os.PathLike | "
                "None = None, smooth: bool = True, mode: str = 'ukf') -> "
                "tuple[numpy.typing.NDArray[numpy.float64], numpy.typing.NDArray[numpy.float64]]"),
        nb::arg("imu"), nb::kw_only(), nb::arg("params").none() = nb::none(),
        nb::arg("smooth") = true, nb::arg("mode") = "ukf",
        "The second half of estimate(): runFilter over a prepared recording, (q_world_body "
        "(N, 4), attitude_covariance (N, 3, 3)); run it again with other params on the same "
        "recording.");

  m.def("estimate", &estimate,
        nb::sig("def estimate(t: numpy.typing.ArrayLike, gyro: numpy.typing.ArrayLike, accel: "
                "numpy.typing.ArrayLike, *, calibration: Calibration | str | os.PathLike | None = "
                "None, params: FilterParams | str | os.PathLike | None = None, smooth: bool = "
                "True, mode: str = 'ukf') -> tuple[numpy.typing.NDArray[numpy.float64], "
                "numpy.typing.NDArray[numpy.float64]]"),
        nb::arg("t"), nb::arg("gyro"), nb::arg("accel"), nb::kw_only(),
        nb::arg("calibration").none() = nb::none(), nb::arg("params").none() = nb::none(),
        nb::arg("smooth") = true, nb::arg("mode") = "ukf",
        "Orientation of a whole recording, as `ukfpano estimate`: t (N,) s; with calibration "
        "(a Calibration or a JSON path) gyro and accel are raw ESE650 counts (N, 3) in the "
        "orders Wx Wy Wz and Ax Ay Az (load_ese650_imu), else gyro in rad/s and accel in g. "
        "Static start, bias and stuck channels are handled as the CLI does; smooth runs the "
        "RTS smoother. Returns q_world_body (N, 4) w, x, y, z and attitude_covariance "
        "(N, 3, 3) rad^2.");

  m.def(
      "roll_pitch_yaw",
      [](nb::handle q) {
        const InArray<double> a = asArray<double>(q, "q_world_body", {-1, 4}, "N");
        const std::size_t n = a.shape(0);
        nb::ndarray<nb::numpy, double> out = newArray<double>({n, 3});
        for (std::size_t i = 0; i < n; ++i) {
          const double* d = a.data() + 4 * i;
          const Vec3 rpy = rollPitchYaw(Quat(d[0], d[1], d[2], d[3]).normalized());
          for (int k = 0; k < 3; ++k) out.data()[3 * i + k] = rpy(k);
        }
        return out;
      },
      nb::sig("def roll_pitch_yaw(q_world_body: numpy.typing.ArrayLike) -> "
              "numpy.typing.NDArray[numpy.float64]"),
      nb::arg("q_world_body"),
      "(N, 3) roll, pitch, yaw in rad (z-y-x, docs/conventions.md) of (N, 4) w, x, y, z.");

  m.def(
      "evaluate",
      [](nb::handle t, nb::handle q, nb::handle vicon_t, nb::handle vicon_q, nb::handle vicon_valid,
         double vicon_lag_s) -> nb::object {
        const RotationLog estimate = rotationLog(t, q, nb::none(), "t", "q_world_body", "");
        const RotationLog vicon =
            rotationLog(vicon_t, vicon_q, vicon_valid, "vicon_t", "vicon_q", "vicon_valid");
        const std::optional<Metrics> r = evaluate(estimate, vicon, {.vicon_lag_s = vicon_lag_s});
        if (!r) return nb::none();
        return metricsDict(*r);
      },
      nb::sig("def evaluate(t: numpy.typing.ArrayLike, q_world_body: numpy.typing.ArrayLike, "
              "vicon_t: numpy.typing.ArrayLike, vicon_q: numpy.typing.ArrayLike, vicon_valid: "
              "numpy.typing.ArrayLike | None = None, *, vicon_lag_s: float = 0.0) -> dict | None"),
      nb::arg("t"), nb::arg("q_world_body"), nb::arg("vicon_t"), nb::arg("vicon_q"),
      nb::arg("vicon_valid").none() = nb::none(), nb::kw_only(), nb::arg("vicon_lag_s") = 0.0,
      "Errors against Vicon after the heading alignment (docs/filter.md#evaluation), as "
      "`ukfpano estimate --metrics`; None when no valid Vicon frame overlaps.");
}

}  // namespace ukfpano::python
