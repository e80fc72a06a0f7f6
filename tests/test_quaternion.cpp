#include <numbers>
#include <random>
#include <vector>

#include "test_support.hpp"

namespace ukfpano {
namespace {
using test::IsNear;
namespace tol = test::tol;

Vec3 randomAxis(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  return test::draw3(n, rng).normalized();
}

TEST(Quaternion, ExpLogRoundTripOverAllAngles) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(0.0, std::numbers::pi - 1e-6);
  for (int i = 0; i < 2000; ++i) {
    const double a = angle(rng);  // before the axis: see test::draw3
    const Vec3 d = randomAxis(rng) * a;
    EXPECT_TRUE(IsNear(logMap(expMap(d)), d, 1e-9)) << "angle " << d.norm();
    EXPECT_NEAR(expMap(d).norm(), 1.0, tol::kRoundOff);
  }
}

TEST(Quaternion, TinyAnglesAreExact) {
  for (double a : {0.0, 1e-12, 1e-8, 1e-6, 0.05, 0.1199, 0.12, 0.1201}) {
    const Vec3 d = Vec3(1, -2, 0.5).normalized() * a;
    const Quat q = expMap(d);
    const Quat ref(Eigen::AngleAxisd(a, Vec3(1, -2, 0.5).normalized()));
    EXPECT_TRUE(IsNear(q, ref, tol::kRoundOff)) << a;
    EXPECT_NEAR(q.w(), ref.w(), 1e-15) << a;
    EXPECT_TRUE(IsNear(logMap(q), d, 1e-15)) << a;
  }
}

TEST(Quaternion, PiRotationsHaveLogNormPi) {
  for (const Vec3& axis :
       {Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1), Vec3(Vec3(1, 1, 1).normalized())}) {
    const Quat q(Eigen::AngleAxisd(std::numbers::pi, axis));
    const Vec3 v = logMap(q);
    EXPECT_NEAR(v.norm(), std::numbers::pi, 1e-12);
    EXPECT_NEAR(std::abs(v.normalized().dot(axis)), 1.0, 1e-12);
    EXPECT_TRUE(IsNear(expMap(v), q, 1e-12));
  }
}

TEST(Quaternion, SignOfQuaternionDoesNotMatter) {
  std::mt19937 rng(3);
  for (int i = 0; i < 200; ++i) {
    const Quat q = expMap(randomAxis(rng) * 2.0);
    const Quat neg(-q.w(), -q.x(), -q.y(), -q.z());
    EXPECT_TRUE(IsNear(logMap(q), logMap(neg), tol::kRoundOff));
    EXPECT_NEAR(angleBetween(q, neg), 0.0, 1e-7);
    const Quat p = expMap(randomAxis(rng) * 1.0);
    EXPECT_TRUE(IsNear(boxminus(p, q), boxminus(p, neg), tol::kRoundOff));
  }
}

TEST(Quaternion, BoxplusBoxminusAreInverse) {
  std::mt19937 rng(5);
  for (int i = 0; i < 500; ++i) {
    const Quat q = expMap(randomAxis(rng) * 2.5);
    const Vec3 d = randomAxis(rng) * 1.3;
    EXPECT_TRUE(IsNear(boxminus(boxplus(q, d), q), d, 1e-10));
    const Quat r = expMap(randomAxis(rng) * 2.0);
    EXPECT_TRUE(IsNear(boxplus(q, boxminus(r, q)), r, 1e-10));
  }
}

TEST(Quaternion, HamiltonConventionRotatesBodyToWorld) {
  // 90 deg about world z takes body +x to world +y.
  const Quat q_world_body = expMap(Vec3(0, 0, std::numbers::pi / 2));
  EXPECT_TRUE(IsNear(Vec3(q_world_body * Vec3::UnitX()), Vec3::UnitY(), tol::kRoundOff));
  // i * j = k (Hamilton).
  const Quat k = Quat(0, 1, 0, 0) * Quat(0, 0, 1, 0);
  EXPECT_NEAR(k.z(), 1.0, tol::kRoundOff);
}

TEST(Quaternion, MeanOfSymmetricSetIsItsCentre) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const Quat centre = expMap(randomAxis(rng) * 3.0);
    std::vector<Quat> qs;
    for (int j = 0; j < 3; ++j) {
      const Vec3 d = randomAxis(rng) * 0.8;
      qs.push_back(boxplus(centre, d));
      qs.push_back(boxplus(centre, -d));
    }
    // Mix signs: the mean must not care.
    qs[1] = Quat(-qs[1].w(), -qs[1].x(), -qs[1].y(), -qs[1].z());
    const std::vector<double> w(qs.size(), 1.0 / static_cast<double>(qs.size()));
    const auto mean = iterativeMean(qs, w, qs[0]);
    ASSERT_TRUE(mean.has_value());
    EXPECT_TRUE(IsNear(*mean, centre, tol::kIterative));
  }
}

TEST(Quaternion, MeanReportsNonConvergence) {
  const std::vector<Quat> qs = {Quat::Identity(), expMap(Vec3(3.0, 0, 0))};
  const std::vector<double> w = {0.5, 0.5};
  EXPECT_FALSE(iterativeMean(qs, w, Quat::Identity(), {.tolerance_rad = 1e-12, .max_iterations = 1})
                   .has_value());
}

TEST(Quaternion, RollPitchYawRoundTripAndWrap) {
  for (double r : {-3.0, -0.5, 0.0, 1.0, 3.1})
    for (double p : {-1.5, -0.3, 0.0, 0.7, 1.5})
      for (double y : {-3.1, -1.0, 0.0, 2.0, 3.1}) {
        const Vec3 rpy = rollPitchYaw(fromRollPitchYaw(r, p, y));
        EXPECT_TRUE(
            IsNear(fromRollPitchYaw(rpy[0], rpy[1], rpy[2]), fromRollPitchYaw(r, p, y), 1e-9));
      }
  EXPECT_NEAR(wrapAngle(3 * std::numbers::pi), std::numbers::pi, 1e-12);
  EXPECT_NEAR(wrapAngle(-std::numbers::pi / 2 - 4 * std::numbers::pi), -std::numbers::pi / 2,
              1e-12);
}

TEST(Quaternion, SlerpEndpointsAndMidpoint) {
  const Quat a = expMap(Vec3(0.1, 0.2, 0.3));
  const Quat b = expMap(Vec3(-1.0, 0.5, 2.0));
  EXPECT_TRUE(IsNear(slerp(a, b, 0.0), a, tol::kRoundOff));
  EXPECT_TRUE(IsNear(slerp(a, b, 1.0), b, 1e-12));
  const Quat m = slerp(a, b, 0.5);
  EXPECT_NEAR(angleBetween(a, m), angleBetween(m, b), 1e-12);
  const Quat b_neg(-b.w(), -b.x(), -b.y(), -b.z());
  EXPECT_TRUE(IsNear(slerp(a, b_neg, 0.5), m, 1e-12));
}

}  // namespace
}  // namespace ukfpano
