#include "ukfpano/filter/smoother.hpp"

#include <Eigen/Cholesky>

#include "ukfpano/filter/detail/column_solve.hpp"
#include "ukfpano/filter/detail/forward_pass.hpp"
#include "ukfpano/filter/ukf.hpp"

namespace ukfpano {
namespace {

/// Covariance moved from the tangent space at one mean to the space at another, reached by
/// the rotation vector `d`: the rotation block by the Jacobian `J`, the bias block unchanged
/// (Euclidean).
/// T P T^T with T = diag(J, I), by blocks: the identity's products are left out.
template <int N>
Eigen::Matrix<double, N, N> transported(const Eigen::Matrix<double, N, N>& P, const Mat3& J) {
  Eigen::Matrix<double, N, N> out;
  const Mat3 JPrr = J * P.template topLeftCorner<3, 3>();
  out.template topLeftCorner<3, 3>().noalias() = JPrr * J.transpose();
  if constexpr (N == 6) {
    out.template topRightCorner<3, 3>().noalias() = J * P.template topRightCorner<3, 3>();
    out.template bottomLeftCorner<3, 3>() = out.template topRightCorner<3, 3>().transpose();
    out.template bottomRightCorner<3, 3>() = P.template bottomRightCorner<3, 3>();
  }
  return out;
}

/// The backward pass of Saerkkae 2008 (eqs. 14-17) over `steps`, from the last record.
template <int N>
void backwardPass(const std::vector<detail::ForwardStep<N>>& steps,
                  std::vector<OrientationEstimate>& out, std::size_t first) {
  using Ukf = QuaternionUkf<N>;
  using Cov = typename Ukf::Cov;
  if (steps.empty()) return;
  auto write = [&](std::size_t k, const AttitudeState& x, const Cov& P) {
    OrientationEstimate& e = out[first + k];
    e.q_world_body = x.q_world_body;
    e.gyro_bias_rad_s = x.gyro_bias_rad_s;
    e.attitude_covariance = P.template topLeftCorner<3, 3>();
  };
  AttitudeState x_s = steps.back().x_filtered;
  Cov P_s = steps.back().P_filtered;
  write(steps.size() - 1, x_s, P_s);
  for (std::size_t k = steps.size() - 1; k-- > 0;) {
    const detail::ForwardStep<N>& next = steps[k + 1];
    const detail::ForwardStep<N>& here = steps[k];
    const Eigen::LLT<Cov> llt(next.P_predicted);
    if (!next.linked || llt.info() != Eigen::Success) {
      // No prediction joins the two (or it cannot be inverted): restart from the filter.
      x_s = here.x_filtered;
      P_s = here.P_filtered;
    } else {
      const Cov G = detail::solveByColumns(llt, Cov(next.cross.transpose()))
                        .transpose();  // C P^-1 (P symmetric)
      const typename Ukf::Tangent delta = Ukf::boxminusState(x_s, next.x_predicted);
      const Cov P_next = transported<N>(P_s, rightJacobianInverse(delta.template head<3>().eval()));
      typename Ukf::Tangent step = G * delta;
      // Heading-safe, as the filter's update (docs/filter.md): gravity says nothing about
      // heading, yet the yaw-tilt and yaw-bias correlations in P would let the tilt
      // corrections of later samples turn the heading (with the 6-D state, by up to 8 deg of
      // mean error on set 3). The rotation part of the correction is kept normal to the up
      // direction, so the smoother moves tilt and bias, never heading.
      const Vec3 up_body = gravityModel(here.x_filtered);
      step.template head<3>() -= up_body * up_body.dot(step.template head<3>());
      x_s = Ukf::boxplusState(here.x_filtered, step);
      const Cov P = here.P_filtered + G * (P_next - next.P_predicted) * G.transpose();
      P_s = transported<N>(P, rightJacobian(step.template head<3>().eval()));
      P_s = 0.5 * (P_s + P_s.transpose());
    }
    write(k, x_s, P_s);
  }
}

}  // namespace

struct OrientationSmoother::Impl {
  OrientationFilter filter;
  detail::ForwardPass pass;
  std::vector<OrientationEstimate> filtered;  ///< one per call, as returned
  bool bias_state;

  explicit Impl(const FilterParams& p) : filter(p), bias_state(p.bias_state) {}
};

OrientationSmoother::OrientationSmoother(const FilterParams& params)
    : impl_(std::make_unique<Impl>(params)) {
  impl_->filter.recordForwardPass(&impl_->pass);
}
OrientationSmoother::~OrientationSmoother() = default;
OrientationSmoother::OrientationSmoother(OrientationSmoother&&) noexcept = default;
OrientationSmoother& OrientationSmoother::operator=(OrientationSmoother&&) noexcept = default;

void OrientationSmoother::initialize(double t, const Quat& q_world_body) {
  impl_->filter.initialize(t, q_world_body);
  impl_->filtered.push_back(impl_->filter.estimate());
}

OrientationEstimate OrientationSmoother::update(double t, const Vec3& gyro_rad_s,
                                                const Vec3& accel_g, std::uint8_t faults) {
  impl_->filtered.push_back(impl_->filter.update(t, gyro_rad_s, accel_g, faults));
  return impl_->filtered.back();
}

const OrientationFilter& OrientationSmoother::filter() const { return impl_->filter; }
std::size_t OrientationSmoother::size() const { return impl_->filtered.size(); }

void OrientationSmoother::reserve(std::size_t samples) {
  impl_->filtered.reserve(samples);
  // Only the state size in use gets a record.
  if (impl_->bias_state)
    impl_->pass.steps6.reserve(samples);
  else
    impl_->pass.steps3.reserve(samples);
}

std::vector<OrientationEstimate> OrientationSmoother::smooth() const {
  std::vector<OrientationEstimate> out = impl_->filtered;
  // Calls refused before the first accepted sample have no record (nothing to smooth).
  const std::size_t records = impl_->pass.steps3.size() + impl_->pass.steps6.size();
  UKFPANO_ENSURE(records <= out.size());
  const std::size_t first = out.size() - records;
  backwardPass(impl_->pass.steps3, out, first);
  backwardPass(impl_->pass.steps6, out, first);
  return out;
}

std::size_t OrientationSmoother::bytesPerSample(const FilterParams& params) {
  return sizeof(OrientationEstimate) +
         (params.bias_state ? sizeof(detail::ForwardStep<6>) : sizeof(detail::ForwardStep<3>));
}

}  // namespace ukfpano
