#include "test_support.hpp"
#include "ukfpano/filter/estimator.hpp"
#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/filter/faults.hpp"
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

}  // namespace
}  // namespace ukfpano
