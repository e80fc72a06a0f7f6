#include <fstream>

#include "mat_writer.hpp"
#include "test_support.hpp"
#include "ukfpano/io/csv.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/io/json_io.hpp"
#include "ukfpano/io/mat_loader.hpp"

namespace ukfpano {
namespace {
namespace fs = std::filesystem;

class Loaders : public test::TempDirTest {
 protected:
  fs::path file(const std::string& name) const { return dir_ / name; }
};

/// Expects InputError whose message names the file and contains `problem`.
template <class F>
void expectInputError(F&& load, const fs::path& path, const std::string& problem) {
  try {
    load(path);
    ADD_FAILURE() << "no error for " << path << " (expected '" << problem << "')";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(problem), std::string::npos) << e.what();
  }
}

void writeText(const fs::path& p, const std::string& s) { std::ofstream(p) << s; }

TEST_F(Loaders, ImuMatValidFileLoadsAndReordersGyro) {
  std::vector<std::uint16_t> vals(6 * 3);
  for (size_t k = 0; k < 3; ++k)
    for (size_t r = 0; r < 6; ++r) vals[k * 6 + r] = static_cast<std::uint16_t>(100 * r + k);
  std::vector<double> ts = {1.0, 1.01, 1.02};
  test::writeMat(file("ok.mat"), {{"vals", MAT_C_UINT16, MAT_T_UINT16, {6, 3}, vals.data()},
                                  {"ts", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, 3}, ts.data()}});
  const RawImuLog log = io::loadEse650Imu(file("ok.mat"));
  ASSERT_EQ(log.size(), 3u);
  EXPECT_EQ(log.counts[1][kAx], 1);
  EXPECT_EQ(log.counts[1][kWz], 301);  // file row 3 is Wz
  EXPECT_EQ(log.counts[1][kWx], 401);
  EXPECT_EQ(log.counts[1][kWy], 501);
}

TEST_F(Loaders, ImuMatBadInputs) {
  auto load = [](const fs::path& p) { io::loadEse650Imu(p); };
  expectInputError(load, file("missing.mat"), "no such file");
  writeText(file("empty.mat"), "");
  expectInputError(load, file("empty.mat"), "empty file");
  writeText(file("text.mat"),
            "this is not a mat file at all, just some text padding it out to 128 "
            "bytes..........................................................");
  expectInputError(load, file("text.mat"), "not a readable MATLAB");

  std::vector<double> ts = {1.0, 1.01, 1.02};
  test::writeMat(file("novals.mat"), {{"ts", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, 3}, ts.data()}});
  expectInputError(load, file("novals.mat"), "missing variable 'vals'");

  std::vector<std::uint16_t> five(5 * 3, 500);
  test::writeMat(file("shape.mat"), {{"vals", MAT_C_UINT16, MAT_T_UINT16, {5, 3}, five.data()},
                                     {"ts", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, 3}, ts.data()}});
  expectInputError(load, file("shape.mat"), "'vals' must be 6 x N, found 5x3");

  std::vector<float> fl(18, 500.f);
  test::writeMat(file("type.mat"), {{"vals", MAT_C_SINGLE, MAT_T_SINGLE, {6, 3}, fl.data()},
                                    {"ts", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, 3}, ts.data()}});
  expectInputError(load, file("type.mat"), "'vals' must be uint16");

  test::writeImuMat(file("dup.mat"), 3, {1.0, 1.01, 1.01});
  expectInputError(load, file("dup.mat"), "not strictly increasing at index 2 (duplicate)");
  test::writeImuMat(file("back.mat"), 3, {1.0, 1.02, 1.01});
  expectInputError(load, file("back.mat"), "not strictly increasing at index 2");
  test::writeImuMat(file("nan.mat"), 3, {1.0, std::nan(""), 1.02});
  expectInputError(load, file("nan.mat"), "non-finite value at index 1");
  test::writeImuMat(file("count.mat"), 3, {1.0, 1.01, 1.02, 1.03});
  expectInputError(load, file("count.mat"), "'vals' has 3 samples but 'ts' has 4");

  std::vector<double> big(18, 5000.0);
  test::writeMat(file("range.mat"), {{"vals", MAT_C_DOUBLE, MAT_T_DOUBLE, {6, 3}, big.data()},
                                     {"ts", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, 3}, ts.data()}});
  expectInputError(load, file("range.mat"), "not a 10-bit count");

  // Truncated: a valid file cut in half.
  test::writeImuMat(file("full.mat"), 2000);
  const auto size = fs::file_size(file("full.mat"));
  fs::copy_file(file("full.mat"), file("trunc.mat"));
  fs::resize_file(file("trunc.mat"), size / 2);
  expectInputError(load, file("trunc.mat"), "truncated");
}

TEST_F(Loaders, ViconMatBadInputsAndNanFrames) {
  auto load = [](const fs::path& p) { io::loadVicon(p); };
  std::vector<double> ts = {1.0, 1.01};
  std::vector<double> rots(18, 0.0);
  for (int k = 0; k < 2; ++k) rots[k * 9 + 0] = rots[k * 9 + 4] = rots[k * 9 + 8] = 1.0;
  rots[9] = std::nan("");
  test::writeMat(file("v.mat"), {{"rots", MAT_C_DOUBLE, MAT_T_DOUBLE, {3, 3, 2}, rots.data()},
                                 {"ts", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, 2}, ts.data()}});
  const io::ViconLog v = io::loadVicon(file("v.mat"));
  EXPECT_TRUE(v.rotations.valid[0]);
  EXPECT_FALSE(v.rotations.valid[1]);

  test::writeMat(file("v2.mat"), {{"rots", MAT_C_DOUBLE, MAT_T_DOUBLE, {9, 2}, rots.data()},
                                  {"ts", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, 2}, ts.data()}});
  expectInputError(load, file("v2.mat"), "'rots' must be 3 x 3 x N, found 9x2");
  test::writeMat(file("v3.mat"), {{"rots", MAT_C_DOUBLE, MAT_T_DOUBLE, {3, 3, 2}, rots.data()}});
  expectInputError(load, file("v3.mat"), "missing variable 'ts'");
}

TEST_F(Loaders, ImuCsv) {
  writeText(file("ok.csv"),
            "t,gx,gy,gz,ax,ay,az\n0.0,0.1,0.2,0.3,0,0,9.80665\n0.01,0,0,0,0,0,9.80665\n");
  const ImuLog log = io::loadImuCsv(file("ok.csv"));
  ASSERT_EQ(log.size(), 2u);
  EXPECT_NEAR(log[0].accel_g.z(), 1.0, 1e-12);
  EXPECT_NEAR(log[0].gyro_rad_s.y(), 0.2, 1e-12);

  auto load = [](const fs::path& p) { io::loadImuCsv(p); };
  expectInputError(load, file("none.csv"), "no such file");
  constexpr const char* kHeader = "t,gx,gy,gz,ax,ay,az\n";
  struct Case {
    std::string name, content, problem;
  };
  for (const Case& c : {
           Case{"empty.csv", "", "empty file"},
           Case{"hdr.csv", "time,gx\n1,2\n", "header must be 't,gx,gy,gz,ax,ay,az'"},
           Case{"rows.csv", kHeader, "no data rows"},
           Case{"nan.csv", std::string(kHeader) + "0,nan,0,0,0,0,9.8\n",
                "line 2: field 2 is not a finite number"},
           Case{"short.csv", std::string(kHeader) + "0,0,0,0,0,0\n",
                "line 2: expected 7 comma-separated fields"},
           Case{"dup.csv", std::string(kHeader) + "0,0,0,0,0,0,9.8\n0,0,0,0,0,0,9.8\n",
                "line 3: time duplicates the previous row"},
           Case{"trunc.csv", std::string(kHeader) + "0,0,0,0,0,0,9.8\n0.01,0,0,0,0,0.", "line 3"},
       }) {
    writeText(file(c.name), c.content);
    expectInputError(load, file(c.name), c.problem);
  }
}

TEST_F(Loaders, RotationCsvRoundTrip) {
  RotationLog r{{1.0, 2.0}, {Quat::Identity(), expMap(Vec3(0.1, 0.2, 0.3))}, {true, true}};
  io::writeRotationCsv(file("rot.csv"), r);
  const RotationLog back = io::loadRotationCsv(file("rot.csv"));
  ASSERT_EQ(back.size(), 2u);
  EXPECT_TRUE(test::IsNear(back.q_world_body[1], r.q_world_body[1], 1e-8));
  std::ifstream in(file("rot.csv"));
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "t,qw,qx,qy,qz");
}

TEST_F(Loaders, CalibrationJsonRoundTripAndErrors) {
  const Calibration c = Calibration::shipped();
  const Calibration back = io::calibrationFromJson(io::toJson(c), "x");
  EXPECT_LT((back.gyro_matrix - c.gyro_matrix).norm(), 1e-15);
  nlohmann::json j = io::toJson(c);
  j.erase("gyro_matrix");
  EXPECT_THROW(io::calibrationFromJson(j, "x"), io::InputError);
  j = io::toJson(c);
  j["vicon_lag_s"] = "soon";
  EXPECT_THROW(io::calibrationFromJson(j, "x"), io::InputError);
  writeText(file("bad.json"), "{ not json");
  expectInputError([](const fs::path& p) { io::readJsonFile(p); }, file("bad.json"),
                   "invalid JSON");
}

/// The compiled-in calibration is data/calibration.json, exactly.
TEST_F(Loaders, ShippedCalibrationIsTheJsonFile) {
  const auto path = std::filesystem::path(UKFPANO_SOURCE_DIR) / "data/calibration.json";
  const Calibration file = io::calibrationFromJson(io::readJsonFile(path), path.string());
  const Calibration shipped = Calibration::shipped();
  EXPECT_EQ(shipped.accel_matrix, file.accel_matrix);
  EXPECT_EQ(shipped.accel_offset_g, file.accel_offset_g);
  EXPECT_EQ(shipped.gyro_matrix, file.gyro_matrix);
  EXPECT_EQ(shipped.gyro_bias_counts, file.gyro_bias_counts);
  EXPECT_EQ(shipped.vicon_lag_s, file.vicon_lag_s);
  EXPECT_EQ(shipped.method, file.method);
}

TEST_F(Loaders, FilterParamsJsonRoundTripAndErrors) {
  FilterParams p;
  p.bias_state = false;
  p.nis_gate = 7.5;
  p.min_accel_g = 0.0;  // allowed: never skip an update
  const FilterParams back = io::filterParamsFromJson(io::toJson(p), "x");
  EXPECT_EQ(back.bias_state, false);
  EXPECT_EQ(back.nis_gate, 7.5);
  EXPECT_EQ(back.min_accel_g, 0.0);
  EXPECT_EQ(back.initial_bias_sigma, p.initial_bias_sigma);
  nlohmann::json j = io::toJson(p);
  j["accel_noise"] = 0.0;
  EXPECT_THROW(io::filterParamsFromJson(j, "x"), io::InputError);
  j = io::toJson(p);
  j.erase("fault_rate_noise");
  EXPECT_THROW(io::filterParamsFromJson(j, "x"), io::InputError);
}

}  // namespace
}  // namespace ukfpano
