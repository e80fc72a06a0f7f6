#include <array>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include "test_support.hpp"
#include "ukfpano/filter/estimator.hpp"
#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/filter/faults.hpp"
#include "ukfpano/filter/prepare.hpp"
#include "ukfpano/filter/quantisation.hpp"
#include "ukfpano/io/csv.hpp"
#include "ukfpano/io/json_io.hpp"
#include "ukfpano/io/mat_loader.hpp"
#include "ukfpano/sim/imu_simulator.hpp"

namespace ukfpano {
namespace {

/// Sticks all three gyro channels near 382-384 counts (the ESE650 fault) for [first, end).
void injectGyroFault(RawImuLog& raw, std::size_t first, std::size_t end) {
  for (std::size_t k = first; k < end; ++k) {
    raw.counts[k][kWx] = 383 + static_cast<double>(k % 2);
    raw.counts[k][kWy] = 384;
    raw.counts[k][kWz] = 382;
  }
}

TEST(Faults, DetectsInjectedGyroFlatLine) {
  sim::SimulatedRecording recording = sim::simulateImu({.seed = 4});
  injectGyroFault(recording.raw, 2000, 2250);
  const PreparedImu p = prepareImu(recording.raw, Calibration::datasheet());
  int gyro_intervals = 0;
  for (const FaultInterval& f : p.faults) {
    EXPECT_EQ(f.kind, "flat_line");
    if (f.channel[0] == 'w') {
      ++gyro_intervals;
      EXPECT_EQ(f.first, 2000u);
      EXPECT_EQ(f.count, 250u);
    }
  }
  EXPECT_EQ(gyro_intervals, 3);
  EXPECT_TRUE(isFaulty(p.fault_mask[2100], kWz));
  EXPECT_FALSE(isFaulty(p.fault_mask[1999], kWz));
}

TEST(Faults, NoFalseAlarmsOnCleanSimulatedMotionOrRest) {
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    const sim::SimulatedRecording recording = sim::simulateImu({.seed = seed});
    EXPECT_TRUE(prepareImu(recording.raw, Calibration::datasheet()).faults.empty()) << seed;
  }
}

/// Tilt RMS errors (deg) with the injected 3 s gyro fault handled. Measured roll 1.087 and
/// pitch 0.858 deg (2026-12-15); 10 % and 11 % margin (both were 3 deg).
constexpr double kFaultRollRmsDeg = 1.2;
constexpr double kFaultPitchRmsDeg = 0.95;

TEST(Faults, FilterSurvivesGyroFaultBetterThanIntegratingIt) {
  sim::SimulatedRecording recording = sim::simulateImu({.seed = 5});
  injectGyroFault(recording.raw, 2000, 2300);
  PreparedImu handled = prepareImu(recording.raw, Calibration::datasheet());
  PreparedImu ignored = handled;
  std::fill(ignored.fault_mask.begin(), ignored.fault_mask.end(), 0);
  const FilterParams p;  // shipped
  const Metrics with =
      *evaluate(runFilter(handled, p, FilterMode::kUkf).asRotationLog(), recording.truth);
  const Metrics without =
      *evaluate(runFilter(ignored, p, FilterMode::kUkf).asRotationLog(), recording.truth);
  // Heading through a 3 s gap of fast motion is lost either way; tilt must stay sane.
  EXPECT_LT(with.roll_rms_deg + with.pitch_rms_deg, without.roll_rms_deg + without.pitch_rms_deg);
  EXPECT_LT(with.roll_rms_deg, kFaultRollRmsDeg);
  EXPECT_LT(with.pitch_rms_deg, kFaultPitchRmsDeg);
}

TEST(Faults, DetectsViconNanNonRotationAndJumps) {
  RotationLog v;
  std::vector<Mat3> mats;
  for (int i = 0; i < 100; ++i) {
    const Quat q = expMap(Vec3(0, 0, 0.01 * i));
    v.t.push_back(i * 0.01);
    v.q_world_body.push_back(q);
    v.valid.push_back(true);
    mats.push_back(q.toRotationMatrix());
  }
  for (int i = 20; i < 25; ++i) mats[i].setConstant(std::numeric_limits<double>::quiet_NaN());
  mats[40] *= 2.0;                                                    // not a rotation
  v.q_world_body[60] = boxplus(v.q_world_body[60], Vec3(0.4, 0, 0));  // marker swap
  mats[60] = v.q_world_body[60].toRotationMatrix();
  const auto faults = detectViconFaults(v, mats);
  ASSERT_EQ(faults.size(), 3u);
  EXPECT_EQ(faults[0].kind, "nan");
  EXPECT_EQ(faults[0].first, 20u);
  EXPECT_EQ(faults[0].count, 5u);
  EXPECT_EQ(faults[1].kind, "not_rotation");
  EXPECT_EQ(faults[2].kind, "jump");
  EXPECT_EQ(faults[2].first, 60u);
  EXPECT_FALSE(v.valid[60]);
  EXPECT_TRUE(v.valid[59] && v.valid[61]);
}

// ---- Physical-unit streams: the same rules through each channel's quantisation step.

/// Relative error allowed on an inferred step: the shipped calibration's cross-axis terms
/// (up to 1.5 % of the diagonal) move the recurring difference values by up to that much.
constexpr double kMixedStepRelTol = 0.02;
/// On an exact lattice printed with 9 significant digits (writeImuCsv).
constexpr double kExactStepRelTol = 1e-6;

/// `n` samples of integer counts times `scale` (a slow swing of +-300 counts plus rest noise
/// of 0.6 counts), plus `leak` times a second such channel (a calibration's cross-axis
/// term), each printed with 9 significant digits and read back, as a CSV does.
std::vector<double> scaledCounts(double scale, double leak, std::uint32_t seed,
                                 std::size_t n = 5000) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 0.6);
  std::vector<double> out;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = 0.01 * static_cast<double>(k);
    const double own = std::round(300.0 * std::sin(0.7 * t) + noise(rng));
    const double other = std::round(200.0 * std::cos(1.3 * t) + noise(rng));
    char text[32];
    std::snprintf(text, sizeof text, "%.9g", scale * (own + leak * other));
    out.push_back(std::strtod(text, nullptr));
  }
  return out;
}

TEST(Quantisation, FindsTheStepOfScaledCountsInAFloatCsv) {
  // The ESE650 gyro (datasheet), a GoPro HERO5 gyro (int16 / SCAL), the ESE650 accelerometer.
  for (double scale : {0.0154852, 0.000266, 0.0093739}) {
    const auto step = inferQuantisationStep(scaledCounts(scale, 0.0, 1));
    ASSERT_TRUE(step) << scale;
    EXPECT_NEAR(*step, scale, kExactStepRelTol * scale);
  }
}

TEST(Quantisation, FindsTheStepThroughCrossAxisTerms) {
  const double scale = 0.0154852;
  for (double leak : {-0.008, 0.015}) {
    const auto step = inferQuantisationStep(scaledCounts(scale, leak, 2));
    ASSERT_TRUE(step) << leak;
    EXPECT_NEAR(*step, scale, kMixedStepRelTol * scale) << leak;
  }
}

TEST(Quantisation, NoStepInAnUnquantisedStream) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<double> values;
  for (int k = 0; k < 5000; ++k) values.push_back(0.3 * std::sin(0.007 * k) + noise(rng));
  EXPECT_FALSE(inferQuantisationStep(values));
  // Coarse counts under continuous noise of a third of a step are no longer a lattice.
  std::vector<double> blurred = scaledCounts(0.0154852, 0.0, 4);
  for (double& v : blurred) v += 0.005 * noise(rng) / 0.01;
  EXPECT_FALSE(inferQuantisationStep(blurred));
}

/// The log written by writeImuCsv and read back by loadImuCsv (what `export-imu` and
/// `estimate --imu FILE.csv` do).
ImuLog throughCsv(const ImuLog& log, const std::filesystem::path& path) {
  io::writeImuCsv(path, log);
  return io::loadImuCsv(path);
}

/// Column c (kAx..kWz) of a calibrated log.
std::vector<double> column(const ImuLog& log, int c) {
  std::vector<double> out;
  for (const ImuSample& s : log) out.push_back(c >= kWx ? s.gyro_rad_s[c - kWx] : s.accel_g[c]);
  return out;
}

/// Checks that exactly the three gyro channels are flagged, each over [first, first + count).
void expectGyroFaultsAt(const PreparedImu& p, std::size_t first, std::size_t count) {
  int gyro_intervals = 0;
  for (const FaultInterval& f : p.faults) {
    ASSERT_EQ(f.channel[0], 'w') << f.channel << " at " << f.first;
    ++gyro_intervals;
    EXPECT_EQ(f.first, first) << f.channel;
    EXPECT_EQ(f.count, count) << f.channel;
  }
  EXPECT_EQ(gyro_intervals, 3);
}

class FaultsPhysical : public test::TempDirTest {};

TEST_F(FaultsPhysical, FindsTheStuckGyroInAQuantisedFloatCsv) {
  sim::SimulatedRecording recording = sim::simulateImu({.seed = 4});
  injectGyroFault(recording.raw, 2000, 2250);
  // The shipped (learned) calibration: each physical channel mixes all three counts.
  const Calibration cal = Calibration::shipped();
  const ImuLog csv = throughCsv(prepareImu(recording.raw, cal).samples, dir_ / "imu.csv");
  const PreparedImu p = prepareCalibratedImu(csv);
  for (int c = kWx; c <= kWz; ++c) {
    const double lsb = cal.gyro_matrix(c - kWx, c - kWx);
    EXPECT_NEAR(p.scale.step[c], lsb, kMixedStepRelTol * lsb) << channelName(c);
  }
  expectGyroFaultsAt(p, 2000, 250);
}

TEST_F(FaultsPhysical, NoFalseAlarmsInCleanCsvStreams) {
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    const sim::SimulatedRecording recording = sim::simulateImu({.seed = seed});
    for (const Calibration& cal : {Calibration::datasheet(), Calibration::shipped()}) {
      const ImuLog csv = throughCsv(prepareImu(recording.raw, cal).samples, dir_ / "imu.csv");
      EXPECT_TRUE(prepareCalibratedImu(csv).faults.empty()) << seed << " " << cal.method;
    }
  }
}

TEST(FaultsPhysicalStream, FindsAStuckGyroInAnUnquantisedStream) {
  const sim::SimulatedRecording recording = sim::simulateImu({.seed = 6});
  ImuLog log = prepareImu(recording.raw, Calibration::datasheet()).samples;
  std::mt19937 rng(6);
  std::normal_distribution<double> gyro_noise(0.0, 0.005);   // rad/s: a third of the LSB
  std::normal_distribution<double> accel_noise(0.0, 0.004);  // g
  for (ImuSample& s : log) {
    for (int i = 0; i < 3; ++i) {
      s.gyro_rad_s[i] += gyro_noise(rng);
      s.accel_g[i] += accel_noise(rng);
    }
  }
  ASSERT_FALSE(inferQuantisationStep(column(log, kWx)));
  EXPECT_TRUE(prepareCalibratedImu(log).faults.empty());
  // A float sensor stuck holds one reading, away from rest.
  for (std::size_t k = 2000; k < 2250; ++k) log[k].gyro_rad_s = Vec3(0.21, -0.14, 0.33);
  expectGyroFaultsAt(prepareCalibratedImu(log), 2000, 250);
}

/// A camera-like stream without a static start: 400 Hz, a fine gyro step (0.000266 rad/s,
/// the HERO5's), x and y biased by 0.014 rad/s (0.8 deg/s) and live with noise, z panning
/// from the first sample; the accelerometer holds 1 g with vibration.
ImuLog biasedLiveStream() {
  constexpr double kGyroStep = 0.000266;
  constexpr double kAccelStep = 0.000244;
  std::mt19937 rng(7);
  std::normal_distribution<double> gyro_noise(0.0, 0.01);
  std::normal_distribution<double> accel_noise(0.0, 0.04);
  auto quantise = [](double v, double step) { return step * std::round(v / step); };
  ImuLog log;
  for (int k = 0; k < 4800; ++k) {
    const double t = k / 400.0;
    ImuSample s{.t = t};
    const Vec3 gyro = Vec3(0.014, 0.014, 0.3 * std::cos(0.5 * t)) + test::draw3(gyro_noise, rng);
    const Vec3 accel = test::draw3(accel_noise, rng) + Vec3::UnitZ();
    for (int i = 0; i < 3; ++i) {
      s.gyro_rad_s[i] = quantise(gyro[i], kGyroStep);
      s.accel_g[i] = quantise(accel[i], kAccelStep);
    }
    log.push_back(s);
  }
  return log;
}

TEST(FaultsPhysicalStream, BiasedLiveGyroIsNotStuck) {
  ImuLog log = biasedLiveStream();
  const PreparedImu p = prepareCalibratedImu(log);
  ASSERT_FALSE(p.static_interval);
  EXPECT_TRUE(p.faults.empty());
  // The same stream with x stuck for 0.5 s away from its bias is caught.
  for (std::size_t k = 2000; k < 2200; ++k) log[k].gyro_rad_s.x() = 0.2;
  const PreparedImu stuck = prepareCalibratedImu(log);
  ASSERT_EQ(stuck.faults.size(), 1u);
  EXPECT_EQ(stuck.faults[0].channel, "wx");
  EXPECT_EQ(stuck.faults[0].first, 2000u);
  EXPECT_EQ(stuck.faults[0].count, 200u);
}

TEST(FaultsPhysicalStream, StillBodyWithUnknownRestIsNotStuck) {
  // Coarse steps (the ESE650 LSB) and noise under one: a still gyro reads flat at its bias.
  // 6 s of turning about x at 0.2-0.8 rad/s from the first sample (no static start), then
  // 4 s still with x biased by 0.05 rad/s: x's median sits in the turn, far from the bias.
  constexpr double kGyroStep = 0.0154852;
  constexpr double kAccelStep = 0.0093739;
  std::mt19937 rng(8);
  std::normal_distribution<double> noise(0.0, 0.3);  // steps
  ImuLog log;
  for (int k = 0; k < 1000; ++k) {
    const double t = k / 100.0;
    const bool turning = t < 6.0;
    const Vec3 gyro(turning ? 0.5 + 0.3 * std::sin(4.0 * t) : 0.05, 0.0, 0.0);
    const Vec3 accel(0.0, turning ? 0.3 * std::sin(2.0 * t) : 0.0, 1.0);
    ImuSample s{.t = t};
    for (int i = 0; i < 3; ++i) {
      s.gyro_rad_s[i] = kGyroStep * std::round(gyro[i] / kGyroStep + noise(rng));
      s.accel_g[i] = kAccelStep * std::round(accel[i] / kAccelStep + noise(rng));
    }
    log.push_back(s);
  }
  const PreparedImu p = prepareCalibratedImu(log);
  ASSERT_FALSE(p.static_interval);
  EXPECT_TRUE(p.faults.empty());
  // Read as if the median were a measured rest, the still end would be a stuck gyro: the
  // still accelerometer is what tells bias from fault.
  ChannelScale measured = p.scale;
  measured.rest_measured = true;
  ChannelFaultMask mask;
  RawImuLog units;
  for (const ImuSample& s : log) {
    units.t.push_back(s.t);
    units.counts.push_back((Vec6() << s.accel_g, s.gyro_rad_s).finished());
  }
  const auto faults = detectImuFlatLines(units, measured, mask);
  ASSERT_FALSE(faults.empty());
  EXPECT_EQ(faults[0].channel, "wx");
  EXPECT_GE(faults[0].t_start, 6.0);
}

TEST(FaultsPhysicalStream, EmptyAndTinyLogsHaveNoStepAndNoFault) {
  EXPECT_FALSE(inferQuantisationStep(std::vector<double>{}));
  EXPECT_FALSE(inferQuantisationStep(std::vector<double>{0.5}));
  EXPECT_TRUE(prepareCalibratedImu({}).faults.empty());
  const ImuLog one{{.t = 0.0, .gyro_rad_s = Vec3(0.3, 0, 0), .accel_g = Vec3(0, 0, 1)}};
  EXPECT_TRUE(prepareCalibratedImu(one).faults.empty());
}

TEST(FaultsRealData, GyroFlatLinesInSetFour) {
  UKFPANO_REQUIRE_DATA(test::imuFile(4));
  const PreparedImu p = prepareImu(io::loadEse650Imu(test::imuFile(4)), Calibration::datasheet());
  bool wz = false;
  for (const FaultInterval& f : p.faults)
    if (f.channel == "wz") {
      wz = true;
      EXPECT_EQ(f.first, 634u);  // stuck at 382 counts for 283 samples (about 2.8 s)
      EXPECT_GE(f.count, 280u);
    }
  EXPECT_TRUE(wz);
}

TEST(FaultsRealData, ViconNanRunsAndMarkerSwaps) {
  // Set 2 has two swapped runs: frames 3475-3519 and 3524-3528, each 16 deg off the track.
  for (const auto& [set, kind, frames] :
       {std::tuple{6, "nan", 129u}, std::tuple{7, "nan", 130u}, std::tuple{2, "jump", 50u}}) {
    UKFPANO_REQUIRE_DATA(test::viconFile(set));
    io::ViconLog v = io::loadVicon(test::viconFile(set));
    std::size_t count = 0;
    for (const FaultInterval& f : detectViconFaults(v.rotations, v.matrices))
      if (f.kind == kind) count += f.count;
    EXPECT_EQ(count, frames) << "set " << set << " " << kind;
  }
}

/// Rows of a reference telemetry CSV (`# header`, then t_s and three values).
std::vector<std::array<double, 4>> readReferenceCsv(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<std::array<double, 4>> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::array<double, 4> r{};
    std::istringstream fields(line);
    char comma = 0;
    fields >> r[0] >> comma >> r[1] >> comma >> r[2] >> comma >> r[3];
    rows.push_back(r);
  }
  return rows;
}

/// The GoPro HERO5's gyro step (rad/s) as the reference prints it (6 decimals).
constexpr double kGoProGyroStepRadS = 0.000266;
constexpr double kGoProStepRelTol = 0.01;  ///< the 6-decimal rounding of the reference

TEST(FaultsRealData, GoProTelemetryIsNotFlaggedStuck) {
  const auto dir = test::dataDir() / "real/gopro_karma/reference";
  UKFPANO_REQUIRE_DATA(dir / "gyro.csv");
  UKFPANO_REQUIRE_DATA(dir / "accl.csv");
  const auto gyro = readReferenceCsv(dir / "gyro.csv");
  const auto accl = readReferenceCsv(dir / "accl.csv");
  ASSERT_GT(gyro.size(), 4000u);
  ASSERT_GT(accl.size(), 2000u);
  // The gyro (400 Hz) clocks the log; the accelerometer (200 Hz) is interpolated onto it.
  ImuLog log;
  std::size_t j = 0;
  for (const auto& g : gyro) {
    if (g[0] < accl.front()[0] || g[0] > accl.back()[0]) continue;
    while (j + 2 < accl.size() && accl[j + 1][0] < g[0]) ++j;
    const double s = (g[0] - accl[j][0]) / (accl[j + 1][0] - accl[j][0]);
    Vec3 a;
    for (int i = 0; i < 3; ++i) a[i] = (1.0 - s) * accl[j][i + 1] + s * accl[j + 1][i + 1];
    log.push_back({g[0], Vec3(g[1], g[2], g[3]), a / io::kStandardGravity});
  }
  const PreparedImu p = prepareCalibratedImu(log);
  EXPECT_FALSE(p.static_interval);  // the drone is flying from the first frame
  for (int c = kWx; c <= kWz; ++c)
    EXPECT_NEAR(p.scale.step[c], kGoProGyroStepRadS, kGoProStepRelTol * kGoProGyroStepRadS)
        << channelName(c);
  for (const FaultInterval& f : p.faults)
    ADD_FAILURE() << "flagged " << f.channel << " from " << f.t_start << " s";
}

/// The exported-CSV path (`export-imu` with the shipped calibration, then `estimate` on the
/// CSV) against the raw `.mat` path, both scored as `evaluate --imu` does (lag from the
/// calibrated IMU). The bound on the mean over sets 1-9 (deg); measured 0.001 deg
/// (1.776 against 1.775, 2026-12-15).
constexpr double kCsvPathAgreementDeg = 0.3;

class FaultsRealDataSweep : public test::TempDirTest {};

TEST_F(FaultsRealDataSweep, CsvPathScoresAsTheRawPathOnSets1To9) {
  double raw_sum = 0.0;
  double csv_sum = 0.0;
  for (int n = 1; n <= 9; ++n) {
    UKFPANO_REQUIRE_DATA(test::imuFile(n));
    UKFPANO_REQUIRE_DATA(test::viconFile(n));
    const PreparedImu raw = prepareImu(io::loadEse650Imu(test::imuFile(n)), Calibration::shipped());
    const PreparedImu csv = prepareCalibratedImu(throughCsv(raw.samples, dir_ / "imu.csv"));
    io::ViconLog vicon = io::loadVicon(test::viconFile(n));
    detectViconFaults(vicon.rotations, vicon.matrices);
    const double lag = estimateViconLag(raw.samples, vicon.rotations, 1.0);
    const FilterParams params;  // shipped
    const auto score = [&](const PreparedImu& imu) {
      const auto m = evaluate(runFilter(imu, params, FilterMode::kUkf).asRotationLog(),
                              vicon.rotations, {.vicon_lag_s = lag});
      return m ? m->geodesic_mean_deg : std::numeric_limits<double>::infinity();
    };
    const double raw_deg = score(raw);
    const double csv_deg = score(csv);
    std::printf("set %d: raw %.3f deg, csv %.3f deg, %zu/%zu fault intervals\n", n, raw_deg,
                csv_deg, raw.faults.size(), csv.faults.size());
    raw_sum += raw_deg;
    csv_sum += csv_deg;
  }
  EXPECT_LE(std::abs(csv_sum - raw_sum) / 9.0, kCsvPathAgreementDeg)
      << "raw " << raw_sum / 9.0 << " deg, csv " << csv_sum / 9.0 << " deg";
}
}  // namespace
}  // namespace ukfpano
