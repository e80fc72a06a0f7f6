/// Every input path of every command, table-driven: for each kind of input file a list of bad
/// variants (missing, a directory, empty, garbage, truncated, wrong variables, wrong shapes
/// and types, NaN/Inf, non-increasing and duplicate timestamps, huge declared sizes), run
/// through each loader and through each command option that reads that kind of file. Every
/// case must give one error line naming the file, exit code 2, and no output file.
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <functional>
#include <opencv2/videoio.hpp>
#include <random>

#include "cli_support.hpp"
#include "mat_writer.hpp"
#include "mp4_writer.hpp"
#include "ukfpano/io/cam_file.hpp"
#include "ukfpano/io/csv.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/io/gpmf.hpp"
#include "ukfpano/io/imu_formats.hpp"
#include "ukfpano/io/json_io.hpp"
#include "ukfpano/io/mat_loader.hpp"
#include "ukfpano/media/frame_source.hpp"
#include "ukfpano/media/image_file.hpp"
#include "ukfpano/media/lens_file.hpp"

namespace ukfpano {
namespace {

enum class Kind {
  kImuMat,
  kViconMat,
  kCamMat,
  kRotationCsv,
  kImuCsv,
  kImuMp4,
  kImuGcsv,
  kImuEuroc,
  kCalibJson,
  kParamsJson,
  kImage,
  kVideo,
  kLens
};

const char* kindName(Kind k) {
  switch (k) {
    case Kind::kImuMat:
      return "imu.mat";
    case Kind::kViconMat:
      return "vicon.mat";
    case Kind::kCamMat:
      return "cam.mat";
    case Kind::kRotationCsv:
      return "rot.csv";
    case Kind::kImuCsv:
      return "imu.csv";
    case Kind::kImuMp4:
      return "imu.mp4";
    case Kind::kImuGcsv:
      return "imu.gcsv";
    case Kind::kImuEuroc:
      return "imu0_data.csv";
    case Kind::kCalibJson:
      return "calib.json";
    case Kind::kParamsJson:
      return "params.json";
    case Kind::kImage:
      return "world.png";
    case Kind::kVideo:
      return "cam.mp4";
    case Kind::kLens:
      return "lens.yml";
  }
  return "?";
}

const char* const kGcsvHeader =
    "GYROFLOW IMU LOG\nversion,1.3\nid,test\norientation,YxZ\ntscale,0.001\ngscale,0.001\n"
    "ascale,0.001\n";
const char* const kEurocHeader =
    "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
    "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";

constexpr std::size_t kSamples = 300;  // 3 s at 100 Hz from t = 1000 s
std::vector<double> times(std::size_t n = kSamples) {
  std::vector<double> t(n);
  for (std::size_t i = 0; i < n; ++i) t[i] = 1000.0 + 0.01 * double(i);
  return t;
}

void writeText(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

void writeViconMat(const fs::path& p, std::vector<double> ts, std::size_t rows = 3) {
  std::vector<double> rots(rows * 3 * ts.size(), 0.0);
  for (std::size_t k = 0; k < ts.size(); ++k)
    for (std::size_t i = 0; i < std::min<std::size_t>(rows, 3); ++i)
      rots[k * rows * 3 + i * rows + i] = 1.0;
  test::writeMat(p, {{"rots", MAT_C_DOUBLE, MAT_T_DOUBLE, {rows, 3, ts.size()}, rots.data()},
                     {"ts", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, ts.size()}, ts.data()}});
}

/// 320 x 240 flat frames at 25 fps; fourcc avc1 with a .h264 name makes a raw H.264 stream
/// (no container, so no timestamps).
void writeVideo(const fs::path& p, int fourcc = cv::VideoWriter::fourcc('m', 'p', '4', 'v')) {
  cv::VideoWriter w(p.string(), cv::CAP_FFMPEG, fourcc, 25.0, cv::Size(320, 240));
  for (int k = 0; k < 3; ++k) w.write(cv::Mat(240, 320, CV_8UC3, cv::Scalar(40 * k, 90, 200)));
}

void writeCamMat(const fs::path& p, std::vector<double> ts) {
  FrameStack cam;
  cam.width = 320;
  cam.height = 240;
  cam.ts = std::move(ts);
  cam.rgba.assign(cam.ts.size() * 320 * 240 * 4, 100);
  io::writeCameraFile(p, cam);
}

/// An OpenCV lens file as the camera_calibration sample writes it (cv::FileStorage YAML), a
/// 150 deg fisheye for cam.mat's 320 x 240 frames; each part can be replaced.
const char* const kLensSize = "image_width: 320\nimage_height: 240\n";
std::string lensYaml(
    const std::string& size = kLensSize, const std::string& model = "fisheye_model: 1\n",
    const std::string& matrix = "[ 114.545, 0., 159.5, 0., 114.545, 119.5, 0., 0., 1. ]",
    const std::string& coefficients =
        "rows: 4\n   cols: 1\n   dt: d\n   data: [ "
        "0.05, -0.01, 0.003, -0.0005 ]") {
  return "%YAML:1.0\n---\ncalibration_time: \"Tue Dec 15 09:00:00 2026\"\nnr_of_frames: 25\n" +
         size + "board_width: 9\nboard_height: 6\nsquare_size: 25.\nflags: 0\n" + model +
         "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: " + matrix +
         "\ndistortion_coefficients: !!opencv-matrix\n   " + coefficients +
         "\navg_reprojection_error: 0.21\n";
}

/// A valid file of each kind, consistent with the others (same clock).
void writeGood(Kind k, const fs::path& p) {
  switch (k) {
    case Kind::kImuMat:
      return test::writeImuMat(p, kSamples, times(), 500);
    case Kind::kViconMat:
      return writeViconMat(p, times());
    case Kind::kCamMat:
      return writeCamMat(p, {1000.5, 1001.5});
    case Kind::kRotationCsv: {
      RotationLog r{times(), std::vector<Quat>(kSamples, Quat::Identity()),
                    std::vector<bool>(kSamples, true)};
      return io::writeRotationCsv(p, r);
    }
    case Kind::kImuCsv: {
      ImuLog imu(kSamples);
      for (std::size_t i = 0; i < kSamples; ++i) imu[i] = {times()[i], Vec3::Zero(), Vec3::UnitZ()};
      return io::writeImuCsv(p, imu);
    }
    case Kind::kImuMp4:
      return test::writeBytes(p, test::smallGoproMp4(3));
    case Kind::kImuGcsv: {
      std::string s = std::string(kGcsvHeader) + "t,gx,gy,gz,ax,ay,az\n";
      for (std::size_t i = 0; i < kSamples; ++i) s += std::to_string(i * 10) + ",0,0,0,0,0,1000\n";
      return writeText(p, s);
    }
    case Kind::kImuEuroc: {
      std::string s = kEurocHeader;
      for (std::size_t i = 0; i < kSamples; ++i)
        s += std::to_string(1000000000000ull + i * 10000000ull) + ",0,0,0,0,0,9.8\n";
      return writeText(p, s);
    }
    case Kind::kCalibJson:
      writeText(p, io::toJson(Calibration::datasheet()).dump());
      return;
    case Kind::kParamsJson:
      writeText(p, io::toJson(FilterParams{}).dump());
      return;
    case Kind::kImage: {
      Rgba8Image img(64, 32);
      for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = std::uint8_t(i * 13);
      return media::writeImage(p, img);
    }
    case Kind::kVideo:
      return writeVideo(p);
    case Kind::kLens:
      return writeText(p, lensYaml());
  }
}

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// A camera file of kCorruptFrames noise frames (incompressible, so the compressed `cam` is
/// about their size) whose compressed data is zeroed over kCorruptBytes from its middle, well
/// past the 64 KiB that opening the file inflates. writeCameraFile writes `cam` first, so its
/// element starts at byte 128 with an 8-byte tag.
void writeCorruptCamMat(const fs::path& p) {
  constexpr std::size_t kCorruptFrames = 6, kCorruptBytes = 4096;
  FrameStack cam;
  cam.width = 320;
  cam.height = 240;
  for (std::size_t k = 0; k < kCorruptFrames; ++k) cam.ts.push_back(1000.5 + double(k));
  cam.rgba.resize(kCorruptFrames * cam.frameBytes());
  std::mt19937 rng(11);
  for (auto& b : cam.rgba) b = std::uint8_t(rng());
  io::writeCameraFile(p, cam);
  std::string bytes = readAll(p);
  std::uint32_t element_bytes = 0;
  std::memcpy(&element_bytes, bytes.data() + 132, 4);  // little-endian, as the file says "IM"
  std::fill_n(bytes.begin() + 136 + element_bytes / 2, kCorruptBytes, '\0');
  writeText(p, bytes);
}

struct Variant {
  std::string name;
  std::function<void(const fs::path&)> write;  ///< empty: the file does not exist
  std::string problem;                         ///< a phrase the message must contain
  /// Found while the data streams, after earlier frames went on: the command has started its
  /// work (and may have opened its output) when this one fails.
  bool mid_stream = false;
};

std::vector<Variant> variants(Kind k, const fs::path& scratch) {
  std::vector<Variant> v = {
      {"missing", nullptr, "no such file"},
      {"directory", [](const fs::path& p) { fs::create_directory(p); }, ""},
      {"empty", [](const fs::path& p) { writeText(p, ""); }, ""},
      {"garbage",
       [](const fs::path& p) {
         std::mt19937 rng(3);
         std::string s(777, '\0');
         for (char& c : s) c = char(rng());
         writeText(p, s);
       },
       ""},
      {"truncated",
       [k, scratch](const fs::path& p) {
         writeGood(k, scratch);
         const std::string full = readAll(scratch);
         std::string half = full.substr(0, full.size() / 2);
         // A CSV cut right after a number reads as complete (docs/robustness.md); cut inside a
         // row, after a comma, as an interrupted write usually leaves it.
         if (k == Kind::kRotationCsv || k == Kind::kImuCsv || k == Kind::kImuGcsv ||
             k == Kind::kImuEuroc)
           half.resize(half.rfind(',') + 1);
         writeText(p, half);
       },
       ""},
  };
  if (geteuid() != 0)  // root reads any file: this case runs for everyone but root (CI)
    v.push_back({"unreadable",
                 [k](const fs::path& p) {
                   writeGood(k, p);
                   fs::permissions(p, fs::perms::none);
                 },
                 ""});
  const auto mat = [&](std::string name, std::function<void(const fs::path&)> w, std::string what) {
    v.push_back({std::move(name), std::move(w), std::move(what)});
  };
  std::vector<double> dup = times(), back = times(), nan = times(), inf = times();
  dup[10] = dup[9];
  back[10] = back[9] - 0.5;
  nan[5] = std::numeric_limits<double>::quiet_NaN();
  inf[5] = std::numeric_limits<double>::infinity();
  const fs::path regressions = fs::path(UKFPANO_SOURCE_DIR) / "tests/fuzz/regressions";
  const auto copyOf = [](fs::path from) {
    return
        [from](const fs::path& p) { fs::copy_file(from, p, fs::copy_options::overwrite_existing); };
  };
  switch (k) {
    case Kind::kImuMat:
      mat(
          "wrong variable names",
          [](const fs::path& p) {
            std::vector<double> x(6, 1.0);
            test::writeMat(p, {{"x", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, 6}, x.data()}});
          },
          "missing variable");
      mat(
          "wrong shape",
          [](const fs::path& p) {
            std::vector<std::uint16_t> vals(5 * kSamples, 500);
            std::vector<double> t = times();
            test::writeMat(p, {{"vals", MAT_C_UINT16, MAT_T_UINT16, {5, kSamples}, vals.data()},
                               {"ts", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, kSamples}, t.data()}});
          },
          "vals");
      mat(
          "ts not double",
          [](const fs::path& p) {
            std::vector<std::uint16_t> vals(6 * kSamples, 500);
            std::vector<std::int32_t> t(kSamples);
            for (std::size_t i = 0; i < kSamples; ++i) t[i] = std::int32_t(i);
            test::writeMat(p, {{"vals", MAT_C_UINT16, MAT_T_UINT16, {6, kSamples}, vals.data()},
                               {"ts", MAT_C_INT32, MAT_T_INT32, {1, kSamples}, t.data()}});
          },
          "'ts' must be double");
      mat(
          "duplicate time", [dup](const fs::path& p) { test::writeImuMat(p, kSamples, dup); },
          "duplicate");
      mat(
          "time backwards", [back](const fs::path& p) { test::writeImuMat(p, kSamples, back); },
          "not strictly increasing");
      mat(
          "NaN time", [nan](const fs::path& p) { test::writeImuMat(p, kSamples, nan); },
          "non-finite");
      mat(
          "Inf time", [inf](const fs::path& p) { test::writeImuMat(p, kSamples, inf); },
          "non-finite");
      mat("huge declared dimensions", copyOf(regressions / "mat_dims_tag_1p6_gb.mat5"), "");
      mat("dimensions past the file size", copyOf(regressions / "mat_dims_past_file_size.mat5"),
          "");
      mat("data tag past its variable", copyOf(regressions / "mat_data_tag_4_gb.mat5"), "");
      mat("array flags of 72 bytes", copyOf(regressions / "mat_flags_72_bytes.mat5"),
          "malformed array flags");
      mat("function-handle class of 1e14 elements",
          copyOf(regressions / "mat_function_class_1e14_elements.mat5"), "unsupported array class");
      mat("sparse of 2^32 - 1 non-zeros", copyOf(regressions / "mat_sparse_without_columns.mat5"),
          "non-zeros");
      mat(
          "sparse without columns",
          [copy = copyOf(regressions / "mat_sparse_without_columns.mat5")](const fs::path& p) {
            copy(p);
            std::fstream f(p, std::ios::in | std::ios::out | std::ios::binary);
            f.seekp(500);  // the second variable's nzmax: 4, as its row indices say
            f.write("\x04\0\0\0", 4);
          },
          "data missing");
      break;
    case Kind::kViconMat:
      mat(
          "wrong shape", [](const fs::path& p) { writeViconMat(p, times(), 2); }, "rots");
      mat(
          "duplicate time", [dup](const fs::path& p) { writeViconMat(p, dup); }, "duplicate");
      mat(
          "NaN time", [nan](const fs::path& p) { writeViconMat(p, nan); }, "non-finite");
      mat("huge declared dimensions", copyOf(regressions / "mat_dims_tag_1p6_gb.mat5"), "");
      break;
    case Kind::kCamMat:
      mat(
          "wrong variable names", [](const fs::path& p) { test::writeImuMat(p, 10); },
          "missing variable");
      mat(
          "duplicate time",
          [](const fs::path& p) {
            writeCamMat(p, {1000.5, 1000.5});
          },
          "duplicate");
      mat(
          "NaN time",
          [](const fs::path& p) {
            writeCamMat(p, {1000.5, std::nan("")});
          },
          "non-finite");
      mat("huge declared dimensions", copyOf(regressions / "mat_dims_tag_1p6_gb.mat5"), "");
      // Structure intact, zlib data damaged past what opening inflates: found mid-stream, by
      // the frame that is being inflated, after earlier frames were delivered.
      v.push_back({"corrupt compressed frames", writeCorruptCamMat,
                   "corrupt compressed data in frame", true});
      break;
    case Kind::kRotationCsv:
    case Kind::kImuCsv: {
      const bool imu = k == Kind::kImuCsv;
      const std::string header = imu ? "t,gx,gy,gz,ax,ay,az\n" : "t,qw,qx,qy,qz\n";
      const std::string row0 = imu ? "1000,0,0,0,0,0,9.8\n" : "1000,1,0,0,0\n";
      const std::string row1 = imu ? "1000.01,0,0,0,0,0,9.8\n" : "1000.01,1,0,0,0\n";
      const std::string nan_row = imu ? "1000.01,nan,0,0,0,0,9.8\n" : "1000.01,nan,0,0,0\n";
      const std::string short_row = imu ? "1000.01,0,0,0,0\n" : "1000.01,1,0\n";
      const std::string back_row = imu ? "999,0,0,0,0,0,9.8\n" : "999,1,0,0,0\n";
      const auto text = [](std::string s) { return [s](const fs::path& p) { writeText(p, s); }; };
      mat("wrong header", text("a,b,c\n" + row0 + row1), "header");
      mat("NaN value", text(header + row0 + nan_row), "");
      mat("missing columns", text(header + row0 + short_row), "");
      mat("duplicate time", text(header + row0 + row0), "");
      mat("time backwards", text(header + row0 + back_row), "");
      mat("header only", text(header), "");
      break;
    }
    case Kind::kImuMp4: {
      const auto bytes = [](std::string b) {
        return [b](const fs::path& p) { test::writeBytes(p, b); };
      };
      const auto one = [](test::StreamSpec g, std::vector<std::uint32_t> durations = {}) {
        test::StreamSpec a;
        a.key = "ACCL";
        a.scal = {10};
        a.samples = {{98, 0, 0}};
        test::Mp4Spec spec;
        spec.payloads = {test::payload({g, a}), test::payload({g, a})};
        spec.durations = std::move(durations);
        return test::mp4(spec);
      };
      test::StreamSpec g;
      g.samples = {{1, 2, 3}};
      test::Mp4Spec video;
      video.sample_entry = "avc1";
      video.payloads = {std::string(100, 'v')};
      mat("video without telemetry", bytes(test::mp4(video)), "no GPMF telemetry track");
      mat("payload time backwards", bytes(one(g, {1000, std::uint32_t(-5)})),
          "goes backwards in time");
      test::StreamSpec no_scal = g;
      no_scal.scal.clear();
      mat("GYRO without SCAL", bytes(one(no_scal)), "no SCAL");
      test::StreamSpec empty = g;
      empty.samples.clear();
      mat("empty GYRO", bytes(one(empty)), "no GYRO samples");
      std::string huge = test::smallGoproMp4(2);
      huge.replace(huge.find("moov") - 4, 4, test::be32(1u << 30));
      mat("box size past the file", bytes(huge), "past the end of the file");
      std::string zero = test::smallGoproMp4(2);
      zero.replace(zero.find("stbl") - 4, 4, test::be32(0));
      mat("zero box size inside moov", bytes(zero), "has size 0");
      break;
    }
    case Kind::kImuGcsv: {
      const std::string rows = "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,1\n10,0,0,0,0,0,1\n";
      const auto text = [](std::string s) { return [s](const fs::path& p) { writeText(p, s); }; };
      std::string no_scale = kGcsvHeader;
      no_scale.replace(no_scale.find("gscale"), 6, "xscale");
      mat("no gscale", text(no_scale + rows), "no 'gscale'");
      std::string bad_orientation = kGcsvHeader;
      bad_orientation.replace(bad_orientation.find("YxZ"), 3, "QQQ");
      mat("bad orientation", text(bad_orientation + rows), "not a permutation of XYZ");
      mat("time backwards",
          text(kGcsvHeader + std::string("t,gx,gy,gz,ax,ay,az\n10,0,0,0,0,0,1\n0,0,0,0,0,0,1\n")),
          "precedes");
      break;
    }
    case Kind::kImuEuroc: {
      const auto text = [](std::string s) { return [s](const fs::path& p) { writeText(p, s); }; };
      mat("NaN value", text(kEurocHeader + std::string("1,0,0,0,0,0,9.8\n2,nan,0,0,0,0,9.8\n")),
          "not a finite number");
      mat("time backwards", text(kEurocHeader + std::string("2,0,0,0,0,0,9.8\n1,0,0,0,0,0,9.8\n")),
          "precedes");
      mat("header only", text(kEurocHeader), "no data rows");
      break;
    }
    case Kind::kCalibJson:
    case Kind::kParamsJson:
      mat(
          "not JSON", [](const fs::path& p) { writeText(p, "{\"a\": [1, 2"); }, "invalid JSON");
      mat(
          "wrong type", [](const fs::path& p) { writeText(p, "[1, 2, 3]"); }, "");
      mat(
          "missing keys", [](const fs::path& p) { writeText(p, "{}"); }, "");
      mat(
          "huge number", [](const fs::path& p) { writeText(p, "{\"gyro_noise\": 1e999}"); }, "");
      break;
    case Kind::kLens: {
      const auto yaml = [](std::string text) {
        return [text](const fs::path& p) { writeText(p, text); };
      };
      const std::string fisheye = "fisheye_model: 1\n";
      mat("no camera_matrix", yaml("%YAML:1.0\n---\nimage_width: 320\nimage_height: 240\n"),
          "no camera_matrix");
      mat("no image size", yaml(lensYaml("")), "no image_width");
      mat("NaN focal",
          yaml(lensYaml(kLensSize, fisheye, "[ .nan, 0., 159.5, 0., 114.5, 119.5, 0., 0., 1. ]")),
          "not finite");
      mat("infinite focal",
          yaml(lensYaml(kLensSize, fisheye, "[ .inf, 0., 159.5, 0., 114.5, 119.5, 0., 0., 1. ]")),
          "not finite");
      mat("negative focal",
          yaml(lensYaml(kLensSize, fisheye, "[ -5., 0., 159.5, 0., 114.5, 119.5, 0., 0., 1. ]")),
          "focal lengths must be finite and positive");
      mat("principal point outside",
          yaml(lensYaml(kLensSize, fisheye, "[ 114.5, 0., 900., 0., 114.5, 119.5, 0., 0., 1. ]")),
          "principal point");
      mat("skew",
          yaml(lensYaml(kLensSize, fisheye, "[ 114.5, 2., 159.5, 0., 114.5, 119.5, 0., 0., 1. ]")),
          "skew");
      mat("matrix 2 x 2", yaml(lensYaml(kLensSize, fisheye, "[ 114.5, 0., 0., 114.5 ]")), "");
      mat("not monotonic over the frame",
          yaml(lensYaml(kLensSize, fisheye,
                        "[ 114.545, 0., 159.5, 0., 114.545, 119.5, 0., 0., 1. ]",
                        "rows: 4\n   cols: 1\n   dt: d\n   data: [ -0.2, 0., 0., 0. ]")),
          "monotonic");
      mat("fisheye with 5 coefficients",
          yaml(lensYaml(kLensSize, fisheye,
                        "[ 114.545, 0., 159.5, 0., 114.545, 119.5, 0., 0., 1. ]",
                        "rows: 5\n   cols: 1\n   dt: d\n   data: [ 0.05, 0., 0., 0., 0. ]")),
          "4 distortion_coefficients");
      mat("radtan with 8 coefficients",
          yaml(lensYaml(
              kLensSize, "fisheye_model: 0\n", "[ 277., 0., 159.5, 0., 277., 119.5, 0., 0., 1. ]",
              "rows: 8\n   cols: 1\n   dt: d\n   data: [ 0., 0., 0., 0., 0., 0., 0., 0. ]")),
          "4 or 5");
      mat("no distortion_coefficients",
          yaml("%YAML:1.0\n---\nimage_width: 320\nimage_height: 240\ncamera_matrix: "
               "!!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 277., 0., 159.5, "
               "0., 277., 119.5, 0., 0., 1. ]\n"),
          "no distortion_coefficients");
      break;
    }
    case Kind::kImage:
      mat("huge declared size", copyOf(regressions / "jpeg_header_789_mpixels.jpg"),
          "over the limit");
      mat(
          "text", [](const fs::path& p) { writeText(p, "P3\n"); }, "not a PNG, JPEG or TIFF");
      break;
    case Kind::kVideo:
      mat(
          "raw stream without timestamps",
          [scratch](const fs::path& p) {
            const fs::path raw = scratch.string() + ".h264";
            writeVideo(raw, cv::VideoWriter::fourcc('a', 'v', 'c', '1'));
            fs::rename(raw, p);
          },
          "declares no frames or timestamps");
      break;
  }
  return v;
}

/// Each loader, by the kind of file it reads.
void load(Kind k, const fs::path& p) {
  switch (k) {
    case Kind::kImuMat:
      io::loadEse650Imu(p);
      return;
    case Kind::kViconMat:
      io::loadVicon(p);
      return;
    case Kind::kCamMat: {
      // The streaming reader first, to the end (it meets damage as the frames inflate).
      io::CameraFileStream stream(p);
      while (stream.next(4).count() > 0) {
      }
      io::loadCameraFile(p);
      return;
    }
    case Kind::kRotationCsv:
      io::loadRotationCsv(p);
      return;
    case Kind::kImuCsv:
      io::loadImuCsv(p);
      return;
    case Kind::kImuMp4:
      io::loadGoproImu(p);
      return;
    case Kind::kImuGcsv:
      io::loadGyroflowGcsv(p);
      return;
    case Kind::kImuEuroc:
      io::loadEurocImuCsv(p);
      return;
    case Kind::kCalibJson:
      io::calibrationFromJson(io::readJsonFile(p), p.string());
      return;
    case Kind::kParamsJson:
      io::filterParamsFromJson(io::readJsonFile(p), p.string());
      return;
    case Kind::kImage:
      media::readImage(p);
      return;
    case Kind::kVideo:
      media::loadFrames(p);
      return;
    case Kind::kLens:
      media::readLensFile(p);
      return;
  }
}

constexpr Kind kAllKinds[] = {
    Kind::kImuMat, Kind::kViconMat, Kind::kCamMat,   Kind::kRotationCsv, Kind::kImuCsv,
    Kind::kImuMp4, Kind::kImuGcsv,  Kind::kImuEuroc, Kind::kCalibJson,   Kind::kParamsJson,
    Kind::kImage,  Kind::kVideo,    Kind::kLens};

class BadInputs : public Cli {
 protected:
  fs::path bad(Kind k, const Variant& v) {
    const fs::path p = dir_ / ("bad_" + std::to_string(counter_++) + "_" + kindName(k));
    if (v.write) v.write(p);
    return p;
  }
  void writeGoodInputs() {
    for (Kind k : kAllKinds) writeGood(k, dir_ / kindName(k));
  }
  int counter_ = 0;
};

TEST_F(BadInputs, EveryLoaderRefusesEveryBadVariantWithAnInputError) {
  writeGoodInputs();
  int cases = 0;
  for (Kind k : kAllKinds) {
    ASSERT_NO_THROW(load(k, dir_ / kindName(k))) << kindName(k) << " (the good file)";
    for (const Variant& v : variants(k, dir_ / (std::string("scratch_") + kindName(k)))) {
      ++cases;
      const fs::path p = bad(k, v);
      try {
        load(k, p);
        ADD_FAILURE() << kindName(k) << ", " << v.name << ": accepted";
      } catch (const io::InputError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find(p.string()), std::string::npos)
            << kindName(k) << ", " << v.name << ": " << what;
        EXPECT_NE(what.find(v.problem), std::string::npos)
            << kindName(k) << ", " << v.name << ": " << what;
        EXPECT_EQ(what.find('\n'), std::string::npos) << "one line: " << what;
      } catch (const std::exception& e) {
        ADD_FAILURE() << kindName(k) << ", " << v.name << ": not an InputError: " << e.what();
      }
    }
  }
  RecordProperty("cases", cases);  // the figure docs/robustness.md states
}

/// The commands and the file options they read; `{X}` is replaced by the good file of kind X,
/// `{OUT}` by the output path, and the option under test by the bad file.
struct CommandInput {
  std::string command;  ///< with every required argument, good files as placeholders
  std::string option;   ///< the option whose file is made bad
  Kind kind;
  std::string out = "out";  ///< output file name (must not appear)
};

void PrintTo(const CommandInput& c, std::ostream* os) { *os << c.option << " of: " << c.command; }

std::vector<CommandInput> commandInputs() {
  const std::string imu = " --imu {imu.mat}", vicon = " --vicon {vicon.mat}";
  return {
      {"estimate --out {OUT}" + imu, "--imu", Kind::kImuMat, "rot.csv"},
      {"estimate --out {OUT}" + imu, "--imu", Kind::kImuCsv, "rot.csv"},
      // The .gcsv and EuRoC readers reach the CLI through the same loadImu path as the MP4.
      {"estimate --out {OUT}" + imu, "--imu", Kind::kImuMp4, "rot.csv"},
      {"estimate --out {OUT}" + imu + vicon, "--vicon", Kind::kViconMat, "rot.csv"},
      {"estimate --out {OUT} --calib {calib.json}" + imu, "--calib", Kind::kCalibJson, "rot.csv"},
      {"estimate --out {OUT} --params {params.json}" + imu, "--params", Kind::kParamsJson,
       "rot.csv"},
      {"calibrate --out {OUT}" + imu + vicon, "--imu", Kind::kImuMat, "c.json"},
      {"calibrate --out {OUT}" + imu + vicon, "--vicon", Kind::kViconMat, "c.json"},
      {"tune --passes 1 --out {OUT}" + imu + imu + vicon + vicon, "--imu", Kind::kImuMat, "p.json"},
      {"tune --passes 1 --out {OUT}" + imu + imu + vicon + vicon, "--vicon", Kind::kViconMat,
       "p.json"},
      {"tune --passes 1 --out {OUT} --calib {calib.json}" + imu + imu + vicon + vicon, "--calib",
       Kind::kCalibJson, "p.json"},
      {"tune --passes 1 --out {OUT} --start {params.json}" + imu + imu + vicon + vicon, "--start",
       Kind::kParamsJson, "p.json"},
      {"evaluate --rotations {rot.csv}" + vicon, "--rotations", Kind::kRotationCsv, ""},
      {"evaluate --rotations {rot.csv}" + vicon, "--vicon", Kind::kViconMat, ""},
      {"evaluate --rotations {rot.csv}" + vicon + imu, "--imu", Kind::kImuMat, ""},
      {"export-imu --out {OUT}" + imu, "--imu", Kind::kImuMat, "imu_out.csv"},
      {"export-imu --out {OUT} --calib {calib.json}" + imu, "--calib", Kind::kCalibJson,
       "imu_out.csv"},
      {"run --cpu --out {OUT} --cam {cam.mat} --time-offset 0" + imu, "--imu", Kind::kImuMat,
       "p.png"},
      {"run --cpu --out {OUT} --cam {cam.mat} --time-offset 0" + imu, "--cam", Kind::kCamMat,
       "p.png"},
      {"run --cpu --out {OUT} --cam {cam.mat} --time-offset 0" + imu + vicon, "--vicon",
       Kind::kViconMat, "p.png"},
      {"render --cpu --out {OUT} --cam {cam.mat} --rotations {rot.csv}", "--cam", Kind::kCamMat,
       "p.png"},
      {"run --cpu --out {OUT} --cam {cam.mp4} --time-offset 0" + imu, "--cam", Kind::kVideo,
       "p.png"},
      {"render --cpu --out {OUT} --cam {cam.mp4} --rotations {rot.csv}", "--cam", Kind::kVideo,
       "p.png"},
      {"render --cpu --out {OUT} --cam {cam.mat} --rotations {rot.csv}", "--rotations",
       Kind::kRotationCsv, "p.png"},
      {"render --cpu --out {OUT} --cam {cam.mat}" + vicon, "--vicon", Kind::kViconMat, "p.png"},
      {"render --cpu --out {OUT} --cam {cam.mat}" + imu, "--imu", Kind::kImuMat, "p.png"},
      {"synth --cpu --out {OUT} --world {world.png} --rotations {rot.csv}", "--world", Kind::kImage,
       "c.mat"},
      {"synth --cpu --out {OUT} --world {world.png} --rotations {rot.csv}", "--rotations",
       Kind::kRotationCsv, "c.mat"},
      {"synth --cpu --out {OUT} --world {world.png}" + vicon, "--vicon", Kind::kViconMat, "c.mat"},
      {"align --cam {cam.mat} --rotations {rot.csv}", "--cam", Kind::kCamMat, ""},
      {"align --cam {cam.mat} --rotations {rot.csv}", "--rotations", Kind::kRotationCsv, ""},
      {"refine --out {OUT} --cam {cam.mat} --rotations {rot.csv} --time-offset 0", "--cam",
       Kind::kCamMat, "refined.csv"},
      {"refine --out {OUT} --cam {cam.mat} --rotations {rot.csv} --time-offset 0", "--rotations",
       Kind::kRotationCsv, "refined.csv"},
      {"refine --out {OUT} --cam {cam.mat} --time-offset 0" + imu, "--imu", Kind::kImuMat,
       "refined.csv"},
      // --lens is CameraOptions, shared by render, synth, run, align and refine.
      {"render --cpu --out {OUT} --cam {cam.mat} --rotations {rot.csv} --lens {lens.yml}", "--lens",
       Kind::kLens, "p.png"},
      {"synth --cpu --out {OUT} --world {world.png} --rotations {rot.csv} --lens {lens.yml}",
       "--lens", Kind::kLens, "c.mat"},
      {"run --cpu --out {OUT} --cam {cam.mat} --time-offset 0 --lens {lens.yml}" + imu, "--lens",
       Kind::kLens, "p.png"},
  };
}

class BadCommandInputs : public BadInputs, public ::testing::WithParamInterface<CommandInput> {};

/// The variants a command runs. The first command of commandInputs() that reads a kind runs
/// every variant of it; a later one, a variant per way a load fails (the file cannot be
/// opened, its content is not the format, it ends early) and every variant found mid-stream.
/// A loader throws the same InputError for every variant it refuses, and each command turns it
/// into its one line at one place, so what differs between commands is when they load: before
/// any work, or while the frames stream. The whole table runs through the loaders in-process
/// (BadInputs.EveryLoaderRefusesEveryBadVariantWithAnInputError), under the sanitizers too.
std::vector<Variant> commandVariants(const CommandInput& c, std::vector<Variant> all) {
  const std::vector<CommandInput> commands = commandInputs();
  const auto first = std::find_if(commands.begin(), commands.end(),
                                  [&](const CommandInput& o) { return o.kind == c.kind; });
  if (first->command == c.command && first->option == c.option) return all;
  std::erase_if(all, [](const Variant& v) {
    return !v.mid_stream && v.name != "missing" && v.name != "garbage" && v.name != "truncated";
  });
  return all;
}

TEST_P(BadCommandInputs, GiveOneErrorLineExitTwoAndNoOutput) {
  writeGoodInputs();
  const CommandInput& c = GetParam();
  {
    const std::vector<Variant> all =
        commandVariants(c, variants(c.kind, dir_ / (std::string("scratch_") + kindName(c.kind))));
    RecordProperty("runs", int(all.size()));  // summed, the figure docs/robustness.md states
    for (const Variant& v : all) {
      const fs::path bad_file = bad(c.kind, v);
      const fs::path out = dir_ / ("out_" + (c.out.empty() ? std::string("unused") : c.out));
      std::string args = c.command;
      // The option under test gets the bad file; every other placeholder its good one.
      const std::string opt = " " + c.option + " {";
      const std::size_t at = (" " + args).find(opt);
      ASSERT_NE(at, std::string::npos) << c.command;
      const std::size_t close = args.find('}', at);
      args = args.substr(0, at) + c.option + " " + bad_file.string() + args.substr(close + 1);
      for (Kind k : kAllKinds) {
        const std::string ph = std::string("{") + kindName(k) + "}";
        for (std::size_t i; (i = args.find(ph)) != std::string::npos;)
          args.replace(i, ph.size(), (dir_ / kindName(k)).string());
      }
      for (std::size_t i; (i = args.find("{OUT}")) != std::string::npos;)
        args.replace(i, 5, out.string());
      const CliRun r = runCli(args);
      const std::string what = c.command.substr(0, c.command.find(' ')) + " " + c.option + " (" +
                               kindName(c.kind) + ", " + v.name + ")";
      EXPECT_EQ(r.exit_code, 2) << what << "\n" << r.output;
      EXPECT_NE(r.output.find("ukfpano: error: " + bad_file.string() + ": "), std::string::npos)
          << what << "\n"
          << r.output;
      std::size_t error_lines = 0;
      for (std::size_t i = 0; (i = r.output.find("ukfpano: error:", i)) != std::string::npos; ++i)
        ++error_lines;
      EXPECT_EQ(error_lines, 1u) << what << "\n" << r.output;
      EXPECT_FALSE(fs::exists(out)) << what;
      fs::remove(out);  // so that one accepted case does not fail the next ones
    }
  }
  expectNoTemporaries();
}

std::string caseName(const ::testing::TestParamInfo<CommandInput>& info) {
  std::string name = info.param.command.substr(0, info.param.command.find(' ')) +
                     info.param.option + "_" + kindName(info.param.kind);
  for (char& ch : name)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return name + "_" + std::to_string(info.index);
}

INSTANTIATE_TEST_SUITE_P(EveryCommand, BadCommandInputs, ::testing::ValuesIn(commandInputs()),
                         caseName);

}  // namespace
}  // namespace ukfpano
