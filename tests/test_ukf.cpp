#include "test_support.hpp"
#include "ukfpano/filter/ukf.hpp"

namespace ukfpano {
namespace {
using test::IsNear;
namespace tol = test::tol;

template <int N>
typename QuaternionUkf<N>::Cov randomSpd(unsigned seed) {
  using Cov = typename QuaternionUkf<N>::Cov;
  std::srand(seed);
  const Cov A = Cov::Random() * 0.1;
  return A * A.transpose() + Cov::Identity() * 1e-4;
}

template <int N>
void expectSigmaSetReproducesBelief() {
  const AttitudeState x{expMap(Vec3(0.4, -1.2, 2.0)), Vec3(0.01, -0.02, 0.005)};
  const auto P = randomSpd<N>(42);
  QuaternionUkf<N> ukf(x, P);
  ASSERT_TRUE(ukf.predict(QuaternionUkf<N>::Cov::Zero(), [](const AttitudeState& s) { return s; }));
  EXPECT_TRUE(IsNear(ukf.state().q_world_body, x.q_world_body, tol::kIterative));
  EXPECT_TRUE(IsNear(ukf.state().gyro_bias_rad_s, x.gyro_bias_rad_s, tol::kRoundOff));
  EXPECT_LT((ukf.covariance() - P).cwiseAbs().maxCoeff(), tol::kCovariance);
}

TEST(Ukf, SigmaPointsReproduceMeanAndCovariance3) { expectSigmaSetReproducesBelief<3>(); }
TEST(Ukf, SigmaPointsReproduceMeanAndCovariance6) { expectSigmaSetReproducesBelief<6>(); }

TEST(Ukf, ConstantRotationTransportsCovarianceByAdjoint) {
  const AttitudeState x{expMap(Vec3(0.3, 0.2, -0.1)), Vec3::Zero()};
  const Mat3 P = randomSpd<3>(7);
  QuaternionUkf<3> ukf(x, P);
  const Vec3 w(0.3, -0.7, 1.1);
  ASSERT_TRUE(
      ukf.predict(Mat3::Zero(), [&](const AttitudeState& s) { return processModel(s, w, 1.0); }));
  // Right-multiplying by Exp(w) moves body-frame errors by Ad(Exp(-w)) = R(w)^T.
  const Mat3 Rt = expMap(w).toRotationMatrix().transpose();
  EXPECT_LT((ukf.covariance() - Rt * P * Rt.transpose()).cwiseAbs().maxCoeff(), tol::kCovariance);
  EXPECT_TRUE(IsNear(ukf.state().q_world_body, boxplus(x.q_world_body, w), tol::kIterative));
}

TEST(Ukf, ZeroInnovationKeepsMeanAndShrinksCovariance) {
  const AttitudeState x{expMap(Vec3(0.2, -0.3, 0.0)), Vec3::Zero()};
  QuaternionUkf<3> ukf(x, Mat3::Identity() * 0.01);
  ASSERT_TRUE(ukf.predict(Mat3::Zero(), [](const AttitudeState& s) { return s; }));
  const auto m = ukf.predictMeasurement([](const AttitudeState& s) { return gravityModel(s); });
  const Mat3 before = ukf.covariance();
  ASSERT_TRUE(ukf.update(m, m.z_mean, Mat3::Identity() * 1e-3));
  EXPECT_TRUE(IsNear(ukf.state().q_world_body, x.q_world_body, tol::kIterative));
  EXPECT_LT(ukf.covariance().trace(), before.trace());
  EXPECT_GT(ukf.covariance().determinant(), 0.0);
}

TEST(Ukf, GravityUpdateNeverTouchesHeading) {
  // A tilted state, a correlated covariance and a measurement far from the prediction: the
  // projected update corrects tilt only and keeps the heading variance.
  const AttitudeState x{fromRollPitchYaw(0.5, -0.4, 1.0), Vec3::Zero()};
  Mat3 P = randomSpd<3>(3);
  QuaternionUkf<3> ukf(x, P);
  ASSERT_TRUE(ukf.predict(Mat3::Zero(), [](const AttitudeState& s) { return s; }));
  const auto m = ukf.predictMeasurement([](const AttitudeState& s) { return gravityModel(s); });
  const Vec3 up_body = m.z_mean.normalized();
  const double heading_var = up_body.dot(ukf.covariance() * up_body);
  const Vec3 z = (m.z_mean + Vec3(0.05, -0.03, 0.02)).normalized();
  ASSERT_TRUE(ukf.update(m, z, Mat3::Identity() * 1e-3, m.z_mean));
  const Vec3 step = boxminus(ukf.state().q_world_body, x.q_world_body);
  EXPECT_LT(std::abs(step.dot(up_body)), 1e-12);
  EXPECT_GT(step.norm(), 1e-3);
  EXPECT_NEAR(up_body.dot(ukf.covariance() * up_body), heading_var, 1e-12);
}

TEST(Ukf, PredictReportsNonPositiveCovariance) {
  QuaternionUkf<3> ukf({}, Mat3::Identity() * 0.01);
  const Status s = ukf.predict(-Mat3::Identity(), [](const AttitudeState& x) { return x; });
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.reason(), "P + Q is not positive definite");
  EXPECT_LT((ukf.covariance() - Mat3::Identity() * 0.01).norm(), tol::kRoundOff);
}

}  // namespace
}  // namespace ukfpano
