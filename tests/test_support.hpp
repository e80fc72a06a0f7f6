#pragma once
/// Shared test helpers: named tolerances, IsNear for rotations, and the dataset location.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "ukfpano/filter/quaternion.hpp"

namespace ukfpano::test {

/// Named tolerances (radians unless stated).
namespace tol {
constexpr double kRoundOff = 1e-12;    ///< exact math, double round-off only
constexpr double kIterative = 1e-8;    ///< results of iterative solvers
constexpr double kCovariance = 1e-10;  ///< reproduced covariance entries
}  // namespace tol

/// The clock offset found for the shared camera fixture (synthetic/cam8_jordan_pond_1hz.mat,
/// rendered with +0.120 s) against Vicon set 8, asserted by TimeAlignment and by `ukfpano
/// align` (CliRender). Measured 2026-12-15; the target was 10 ms for error and
/// uncertainty, 0.3 for the confidence.
namespace fixture_offset {
/// |offset - 0.120 s|. Measured 1.04e-6 s; a small absolute margin.
constexpr double kMaxErrorS = 3e-6;
/// Measured 4.52e-6 s; 11 % margin.
constexpr double kMaxUncertaintyS = 5e-6;
/// Measured 0.959; the bound allows 17 % more of 1 - confidence (0.041).
constexpr double kMinConfidence = 0.952;
}  // namespace fixture_offset

/// Three draws of `d` in a fixed order. C++ leaves unspecified the order in which function
/// arguments (and the operands of + and *) are evaluated: `Vec3(d(rng), d(rng), d(rng))` gave
/// GCC and clang different inputs from the same seed. Last component first, the order GCC
/// evaluated them in when the tests' measured bounds were drawn; where a test draws more than
/// one value in one expression it draws them in that order too (right to left).
template <class Distribution, class Engine>
Vec3 draw3(Distribution& d, Engine& rng) {
  const double z = d(rng);
  const double y = d(rng);
  const double x = d(rng);
  return {x, y, z};
}

inline ::testing::AssertionResult IsNear(const Quat& a, const Quat& b, double tolerance) {
  const double angle = angleBetween(a, b);
  if (angle <= tolerance) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "rotations differ by " << angle << " rad > " << tolerance;
}

inline ::testing::AssertionResult IsNear(const Vec3& a, const Vec3& b, double tolerance) {
  const double d = (a - b).norm();
  if (d <= tolerance) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "[" << a.transpose() << "] vs [" << b.transpose()
                                       << "] differ by " << d << " > " << tolerance;
}

/// UKFPANO_DATA, else ../shared/data beside the project.
inline std::filesystem::path dataDir() {
  const char* env = std::getenv("UKFPANO_DATA");
  return env && *env ? std::filesystem::path(env)
                     : std::filesystem::path(UKFPANO_TEST_DATA_DEFAULT);
}

inline bool inCi() {
  const char* ci = std::getenv("CI");
  return ci && *ci && std::string(ci) != "0" && std::string(ci) != "false";
}

/// Dataset tests skip on a developer machine without the data, and fail under CI.
#define UKFPANO_REQUIRE_DATA(path)                                                        \
  do {                                                                                    \
    if (!std::filesystem::exists(path)) {                                                 \
      if (::ukfpano::test::inCi()) FAIL() << "dataset file missing under CI: " << (path); \
      GTEST_SKIP() << "dataset file missing: " << (path) << " (set UKFPANO_DATA)";        \
    }                                                                                     \
  } while (false)

/// Fixture owning a fresh temporary folder per test.
class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string suite = info->test_suite_name();  // "Prefix/Suite" for parametrized tests
    std::replace(suite.begin(), suite.end(), '/', '_');
    dir_ = std::filesystem::temp_directory_path() /
           ("ukfpano_" + suite + "_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

inline std::filesystem::path imuFile(int n) {
  return dataDir() / "ese650/imu" / ("imuRaw" + std::to_string(n) + ".mat");
}
inline std::filesystem::path viconFile(int n) {
  return dataDir() / "ese650/vicon" / ("viconRot" + std::to_string(n) + ".mat");
}

}  // namespace ukfpano::test
