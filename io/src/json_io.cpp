#include "ukfpano/io/json_io.hpp"

#include <cmath>
#include <fstream>

#include "ukfpano/io/errors.hpp"

namespace ukfpano::io {
namespace {

using nlohmann::json;

json matrixJson(const Mat3& m) {
  return json::array(
      {{m(0, 0), m(0, 1), m(0, 2)}, {m(1, 0), m(1, 1), m(1, 2)}, {m(2, 0), m(2, 1), m(2, 2)}});
}
json vectorJson(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

double number(const json& j, const char* key, const std::string& origin) {
  if (!j.is_object() || !j.contains(key))
    throw InputError(origin, std::string("missing key '") + key + "'");
  const json& v = j.at(key);
  if (!v.is_number()) throw InputError(origin, std::string("'") + key + "' must be a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw InputError(origin, std::string("'") + key + "' is not finite");
  return d;
}

Vec3 vector3(const json& j, const char* key, const std::string& origin) {
  if (!j.contains(key) || !j.at(key).is_array() || j.at(key).size() != 3)
    throw InputError(origin, std::string("'") + key + "' must be an array of 3 numbers");
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    const json& e = j.at(key)[static_cast<std::size_t>(i)];
    if (!e.is_number() || !std::isfinite(e.get<double>()))
      throw InputError(origin, std::string("'") + key + "' must hold finite numbers");
    v[i] = e.get<double>();
  }
  return v;
}

Mat3 matrix3(const json& j, const char* key, const std::string& origin) {
  if (!j.contains(key) || !j.at(key).is_array() || j.at(key).size() != 3)
    throw InputError(origin, std::string("'") + key + "' must be a 3 x 3 array");
  Mat3 m;
  for (int r = 0; r < 3; ++r) {
    json row = j.at(key)[static_cast<std::size_t>(r)];
    const Vec3 v = vector3(json{{"row", row}}, "row", origin + " ('" + key + "')");
    m.row(r) = v.transpose();
  }
  return m;
}

}  // namespace

json toJson(const Calibration& c) {
  return {{"accel_matrix", matrixJson(c.accel_matrix)},
          {"accel_offset_g", vectorJson(c.accel_offset_g)},
          {"gyro_matrix", matrixJson(c.gyro_matrix)},
          {"gyro_bias_counts", vectorJson(c.gyro_bias_counts)},
          {"vicon_lag_s", c.vicon_lag_s},
          {"method", c.method}};
}

Calibration calibrationFromJson(const json& j, const std::string& origin) {
  if (!j.is_object()) throw InputError(origin, "calibration must be a JSON object");
  Calibration c;
  c.accel_matrix = matrix3(j, "accel_matrix", origin);
  c.accel_offset_g = vector3(j, "accel_offset_g", origin);
  c.gyro_matrix = matrix3(j, "gyro_matrix", origin);
  c.gyro_bias_counts = vector3(j, "gyro_bias_counts", origin);
  c.vicon_lag_s = number(j, "vicon_lag_s", origin);
  c.method =
      j.contains("method") && j["method"].is_string() ? j["method"].get<std::string>() : "file";
  if (std::abs(c.accel_matrix.determinant()) < 1e-12 ||
      std::abs(c.gyro_matrix.determinant()) < 1e-15)
    throw InputError(origin, "calibration matrices are singular");
  return c;
}

json toJson(const FilterParams& p) {
  json j = json::object();
  for (const FilterParamField& f : kFilterParamFields) {
    if (f.flag)
      j[f.key] = p.*f.flag;
    else
      j[f.key] = p.*f.number;
  }
  return j;
}

FilterParams filterParamsFromJson(const json& j, const std::string& origin) {
  if (!j.is_object()) throw InputError(origin, "filter parameters must be a JSON object");
  FilterParams p;
  for (const FilterParamField& f : kFilterParamFields) {
    if (f.flag) {
      if (!j.contains(f.key) || !j[f.key].is_boolean())
        throw InputError(origin, std::string("'") + f.key + "' must be true or false");
      p.*f.flag = j[f.key].get<bool>();
      continue;
    }
    const double v = number(j, f.key, origin);
    if (f.range == FilterParamField::Range::kPositive && v <= 0.0)
      throw InputError(origin, "noise parameters must be positive");
    if (v < 0.0) throw InputError(origin, std::string("'") + f.key + "' must not be negative");
    p.*f.number = v;
  }
  return p;
}

json toJson(const Metrics& m) {
  return {{"geodesic_mean_deg", m.geodesic_mean_deg},
          {"geodesic_rms_deg", m.geodesic_rms_deg},
          {"geodesic_max_deg", m.geodesic_max_deg},
          {"roll_rms_deg", m.roll_rms_deg},
          {"pitch_rms_deg", m.pitch_rms_deg},
          {"yaw_rms_deg", m.yaw_rms_deg},
          {"tilt_mean_deg", m.tilt_mean_deg},
          {"tilt_rms_deg", m.tilt_rms_deg},
          {"heading_mean_deg", m.heading_mean_deg},
          {"heading_rms_deg", m.heading_rms_deg},
          {"heading_offset_deg", m.heading_offset_deg},
          {"frames_evaluated", m.frames_evaluated},
          {"frames_skipped", m.frames_skipped},
          {"gimbal_frames_excluded_from_roll_yaw", m.gimbal_frames}};
}

json toJson(const std::vector<FaultInterval>& faults) {
  json a = json::array();
  for (const FaultInterval& f : faults)
    a.push_back({{"source", f.source},
                 {"channel", f.channel},
                 {"kind", f.kind},
                 {"t_start", f.t_start},
                 {"t_end", f.t_end},
                 {"first", f.first},
                 {"count", f.count}});
  return a;
}

json readJsonFile(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path.string(), "no such file");
  if (std::filesystem::is_directory(path, ec)) throw InputError(path.string(), "is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot open for reading");
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (in.bad()) throw InputError(path.string(), "read error");
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    throw InputError(path.string(), std::string("invalid JSON: ") + e.what());
  }
}

}  // namespace ukfpano::io
