#include "ukfpano/align/detail/photometric_residuals.hpp"

#include <algorithm>
#include <cmath>

#include "ukfpano/align/detail/huber_scaling.hpp"
#include "ukfpano/render/photometric.hpp"

namespace ukfpano::align::detail {

bool logVignetting(const double v[3], double s, double& out, double* grad) {
  const double V = 1.0 + s * (v[0] + s * (v[1] + s * v[2]));
  if (!(V > render::kMinVignetting)) return false;
  out = std::log(V);
  if (grad) {
    grad[0] = s / V;
    grad[1] = s * s / V;
    grad[2] = s * s * s / V;
  }
  return true;
}

template <int G>
bool sampleResiduals(const PhotometricSample& s, const double* gi, const double* gj,
                     const double v[3], double r[3], double* dr_dv) {
  double lv_i, lv_j, dv_i[3], dv_j[3];
  if (!logVignetting(v, s.s_i, lv_i, dr_dv ? dv_i : nullptr) ||
      !logVignetting(v, s.s_j, lv_j, dr_dv ? dv_j : nullptr))
    return false;
  for (int c = 0; c < 3; ++c) {
    const int g = G == 3 ? c : 0;
    const bool kept = (s.channels >> c) & 1u;
    r[c] = kept ? (s.log_i[c] - gi[g] - lv_i) - (s.log_j[c] - gj[g] - lv_j) : 0.0;
  }
  if (dr_dv)
    for (int k = 0; k < 3; ++k) dr_dv[k] = dv_j[k] - dv_i[k];
  return true;
}

template <int G>
bool pairSampleResiduals(std::span<const PhotometricSample> samples, const double* const* params,
                         double huber, double* residuals, double* const* jacobians) {
  constexpr int kCols[3] = {G, G, 3};
  const std::uint32_t first = samples.empty() ? 0 : samples.front().i;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const PhotometricSample& s = samples[k];
    // Blocks 0 and 1 are the frames of samples.front(); the other direction swaps them.
    const int bi = s.i == first ? 0 : 1, bj = 1 - bi;
    double r[3], dr_dv[3];
    if (!sampleResiduals<G>(s, params[bi], params[bj], params[2], r, dr_dv)) return false;
    const HuberScaling h(r[0] * r[0] + r[1] * r[1] + r[2] * r[2], huber);
    if (jacobians)
      for (int b = 0; b < 3; ++b) {
        if (!jacobians[b]) continue;
        double* J = jacobians[b] + 3 * k * std::size_t(kCols[b]);  // this sample's 3 rows
        std::fill_n(J, 3 * kCols[b], 0.0);
        for (int c = 0; c < 3; ++c) {
          if (!((s.channels >> c) & 1u)) continue;  // a channel left out: a zero row
          if (b == 2)
            std::copy_n(dr_dv, 3, J + 3 * c);
          else
            J[c * kCols[b] + (G == 3 ? c : 0)] = b == bi ? -1.0 : 1.0;
        }
        h.scaleJacobian<3>(r, J, kCols[b]);
      }
    h.scaleResiduals<3>(r);
    for (int c = 0; c < 3; ++c) residuals[3 * k + std::size_t(c)] = r[c];
  }
  return true;
}

template bool sampleResiduals<1>(const PhotometricSample&, const double*, const double*,
                                 const double[3], double[3], double*);
template bool sampleResiduals<3>(const PhotometricSample&, const double*, const double*,
                                 const double[3], double[3], double*);
template bool pairSampleResiduals<1>(std::span<const PhotometricSample>, const double* const*,
                                     double, double*, double* const*);
template bool pairSampleResiduals<3>(std::span<const PhotometricSample>, const double* const*,
                                     double, double*, double* const*);

}  // namespace ukfpano::align::detail
