#include "ukfpano/filter/orientation_filter.hpp"

#include <cmath>
#include <optional>
#include <variant>

#include "ukfpano/filter/detail/forward_pass.hpp"
#include "ukfpano/filter/ukf.hpp"

namespace ukfpano {
namespace {

template <int N>
typename QuaternionUkf<N>::Cov initialCovariance(const FilterParams& p) {
  typename QuaternionUkf<N>::Cov P = QuaternionUkf<N>::Cov::Zero();
  P.template topLeftCorner<3, 3>() =
      Mat3::Identity() * p.initial_attitude_sigma * p.initial_attitude_sigma;
  if constexpr (N == 6)
    P.template bottomRightCorner<3, 3>() =
        Mat3::Identity() * p.initial_bias_sigma * p.initial_bias_sigma;
  return P;
}

/// Adaptive measurement-noise scale alpha (see FilterParams).
double measurementScale(const Vec3& accel_g, const Vec3& innovation, const Mat3& Pzz, const Mat3& R,
                        const FilterParams& p) {
  const double excess = std::abs(accel_g.norm() - 1.0) / p.magnitude_tolerance;
  double alpha = 1.0 + excess * excess;
  const Eigen::LLT<Mat3> llt(Pzz + alpha * R);
  if (llt.info() == Eigen::Success) {
    const double d2 = innovation.dot(llt.solve(innovation));
    if (d2 > p.nis_gate) alpha *= d2 / p.nis_gate;
  }
  return alpha;
}

}  // namespace

const char* stepName(StepKind kind) {
  switch (kind) {
    case StepKind::kInitialised:
      return "initialised";
    case StepKind::kUpdated:
      return "updated";
    case StepKind::kPredicted:
      return "predicted";
    case StepKind::kReset:
      return "reset";
    case StepKind::kSkipped:
      return "skipped";
  }
  return "?";
}

struct OrientationFilter::Impl {
  FilterParams p;
  FilterMode mode;
  Mat3 R;
  QuaternionUkf<3>::Cov P0_3;
  QuaternionUkf<6>::Cov P0_6;
  std::variant<std::monostate, QuaternionUkf<3>, QuaternionUkf<6>> ukf;
  OrientationEstimate last;
  std::size_t updates = 0, rejected = 0, resets = 0, skipped = 0;
  /// The smoother's forward-pass record, or null (the streaming filter keeps nothing).
  detail::ForwardPass* pass = nullptr;
  /// The last accepted sample's gyro and its gyro fault bits: the start of the next interval.
  std::optional<Vec3> interval_start_gyro;
  std::uint8_t interval_start_faults = 0;

  Impl(const FilterParams& params, FilterMode m)
      : p(params),
        mode(m),
        R(Mat3::Identity() * params.accel_noise * params.accel_noise),
        P0_3(initialCovariance<3>(params)),
        P0_6(initialCovariance<6>(params)) {}

  template <int N>
  const typename QuaternionUkf<N>::Cov& initial() const {
    if constexpr (N == 3)
      return P0_3;
    else
      return P0_6;
  }

  void initialize(double t, const Quat& q) {
    interval_start_gyro.reset();
    const AttitudeState x0{q.normalized(), Vec3::Zero()};
    if (p.bias_state)
      ukf.emplace<QuaternionUkf<6>>(x0, P0_6);
    else
      ukf.emplace<QuaternionUkf<3>>(x0, P0_3);
    last.t = t;
    record(StepKind::kInitialised);
    if (pass) {
      if (auto* f3 = std::get_if<QuaternionUkf<3>>(&ukf)) recordStart(*f3);
      if (auto* f6 = std::get_if<QuaternionUkf<6>>(&ukf)) recordStart(*f6);
    }
  }

  template <int N>
  std::vector<detail::ForwardStep<N>>& steps(const QuaternionUkf<N>&) {
    if constexpr (N == 3)
      return pass->steps3;
    else
      return pass->steps6;
  }

  /// The first record, or one after a re-initialisation: nothing links it to what came before.
  template <int N>
  void recordStart(const QuaternionUkf<N>& f) {
    detail::ForwardStep<N>& start = steps(f).emplace_back();
    start.x_predicted = start.x_filtered = f.state();
    start.P_predicted = start.P_filtered = f.covariance();
  }

  /// One sample through step(): its record is filled in place in the forward pass when one is
  /// attached (no copy of the ~1 KB record per sample), else in a scratch record.
  template <int N>
  StepKind stepAndRecord(QuaternionUkf<N>& f, double dt, const Vec3& gyro, const Vec3& accel,
                         std::uint8_t faults) {
    if (!pass) {
      detail::ForwardStep<N> scratch;
      return step(f, dt, gyro, accel, faults, scratch);
    }
    detail::ForwardStep<N>& link = steps(f).emplace_back();
    const StepKind kind = step(f, dt, gyro, accel, faults, link);
    link.x_filtered = f.state();
    link.P_filtered = f.covariance();
    return kind;
  }

  /// A refused sample changes nothing: the identity link (x_pred = x, C = P, so the smoother
  /// gain is I and the smoothed value passes through).
  template <int N>
  void recordUnchanged(const QuaternionUkf<N>& f) {
    steps(f).push_back({.x_predicted = f.state(),
                        .P_predicted = f.covariance(),
                        .cross = f.covariance(),
                        .x_filtered = f.state(),
                        .P_filtered = f.covariance(),
                        .linked = true});
  }

  void record(StepKind kind) {
    std::visit(
        [&](const auto& f) {
          if constexpr (!std::is_same_v<std::decay_t<decltype(f)>, std::monostate>) {
            last.q_world_body = f.state().q_world_body;
            last.gyro_bias_rad_s = f.state().gyro_bias_rad_s;
            last.attitude_covariance = f.covariance().template topLeftCorner<3, 3>();
          }
        },
        ukf);
    last.step = kind;
  }

  /// One sample; `link` receives the prediction into it when a recorder is attached (left
  /// unlinked where the chain breaks: predict-only mode, a numerical reset).
  template <int N>
  StepKind step(QuaternionUkf<N>& f, double dt, Vec3 gyro, const Vec3& a, std::uint8_t faults,
                detail::ForwardStep<N>& link) {
    using Ukf = QuaternionUkf<N>;
    typename Ukf::Cov Q = Ukf::Cov::Zero();
    for (int k = 0; k < 3; ++k) {
      double rate_noise = p.gyro_noise;
      if (isFaulty(faults, kWx + k)) {
        // Stuck axis: propagate at the estimated bias (zero true rate) with wide uncertainty.
        gyro[k] = f.state().gyro_bias_rad_s[k];
        rate_noise = p.fault_rate_noise;
      }
      Q(k, k) = rate_noise * rate_noise * dt;
      if constexpr (N == 6) Q(3 + k, 3 + k) = p.bias_walk * p.bias_walk * dt;
    }
    const typename Ukf::Cov& P0 = initial<N>();
    if (mode == FilterMode::kPredict) {
      f.reset(processModel(f.state(), gyro, dt), P0);
      return StepKind::kPredicted;
    }
    if (!f.predict(Q, [&](const AttitudeState& x) { return processModel(x, gyro, dt); })) {
      ++resets;
      f.reset(processModel(f.state(), gyro, dt), P0);
      return StepKind::kReset;
    }
    if (pass) {
      link.x_predicted = f.state();
      link.P_predicted = f.covariance();
      link.cross = f.predictionCrossCovariance();
      link.linked = true;
    }
    const bool accel_faulty = (faults & 0x07u) != 0;
    if (accel_faulty || a.norm() < p.min_accel_g) {
      ++rejected;
      return StepKind::kPredicted;
    }
    const auto m = f.predictMeasurement([](const AttitudeState& x) { return gravityModel(x); });
    const Vec3 z = a.normalized();
    const double alpha = measurementScale(a, z - m.z_mean, m.Pzz, R, p);
    if (!f.update(m, z, alpha * R, m.z_mean)) {
      ++resets;
      f.reset(f.state(), P0);
      link.linked = false;
      return StepKind::kReset;
    }
    ++updates;
    return StepKind::kUpdated;
  }

  const OrientationEstimate& update(double t, const Vec3& gyro, const Vec3& accel,
                                    std::uint8_t faults) {
    if (!std::isfinite(t) || !gyro.allFinite() || !accel.allFinite() ||
        (!std::holds_alternative<std::monostate>(ukf) && t < last.t)) {
      ++skipped;
      last.step = StepKind::kSkipped;
      if (pass) {
        if (auto* f3 = std::get_if<QuaternionUkf<3>>(&ukf)) recordUnchanged(*f3);
        if (auto* f6 = std::get_if<QuaternionUkf<6>>(&ukf)) recordUnchanged(*f6);
      }
      return last;
    }
    constexpr std::uint8_t kGyroBits = (1u << kWx) | (1u << kWy) | (1u << kWz);
    if (std::holds_alternative<std::monostate>(ukf)) {
      initialize(t, attitudeFromGravity(accel));
      interval_start_gyro = gyro;
      interval_start_faults = faults & kGyroBits;
      return last;
    }
    const double dt = t - last.t;
    // The gyro samples the rate at its stamps, so the interval's mean rate is the trapezoid
    // of its two ends; an axis stuck at either end is stuck over the interval. Only the first
    // interval after initialize(t, q) has no start sample, and takes its end's rate.
    const Vec3 mean_gyro = interval_start_gyro ? Vec3(0.5 * (*interval_start_gyro + gyro)) : gyro;
    const std::uint8_t interval_faults = faults | interval_start_faults;
    interval_start_gyro = gyro;
    interval_start_faults = faults & kGyroBits;
    StepKind kind;
    if (auto* f6 = std::get_if<QuaternionUkf<6>>(&ukf))
      kind = stepAndRecord(*f6, dt, mean_gyro, accel, interval_faults);
    else
      kind = stepAndRecord(std::get<QuaternionUkf<3>>(ukf), dt, mean_gyro, accel, interval_faults);
    last.t = t;
    record(kind);
    return last;
  }
};

OrientationFilter::OrientationFilter(const FilterParams& params, FilterMode mode)
    : impl_(std::make_unique<Impl>(params, mode)) {}
OrientationFilter::~OrientationFilter() = default;
OrientationFilter::OrientationFilter(OrientationFilter&&) noexcept = default;
OrientationFilter& OrientationFilter::operator=(OrientationFilter&&) noexcept = default;

void OrientationFilter::initialize(double t, const Quat& q_world_body) {
  UKFPANO_ENSURE(std::isfinite(t) && q_world_body.coeffs().allFinite() &&
                 q_world_body.norm() > 0.5);
  impl_->initialize(t, q_world_body);
}

OrientationEstimate OrientationFilter::update(double t, const Vec3& gyro_rad_s, const Vec3& accel_g,
                                              std::uint8_t faults) {
  return impl_->update(t, gyro_rad_s, accel_g, faults);
}

bool OrientationFilter::initialized() const {
  return !std::holds_alternative<std::monostate>(impl_->ukf);
}
const OrientationEstimate& OrientationFilter::estimate() const { return impl_->last; }
std::size_t OrientationFilter::updates() const { return impl_->updates; }
std::size_t OrientationFilter::rejected() const { return impl_->rejected; }
std::size_t OrientationFilter::resets() const { return impl_->resets; }
std::size_t OrientationFilter::skipped() const { return impl_->skipped; }
void OrientationFilter::recordForwardPass(detail::ForwardPass* pass) { impl_->pass = pass; }

}  // namespace ukfpano
