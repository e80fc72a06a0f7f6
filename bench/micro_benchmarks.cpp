// Google Benchmark micro-benchmarks: the UKF step, its pieces, and one shader dispatch.
// Figures, not tests: `build/bench/ukfpano_micro_benchmarks --benchmark_format=json`.
#include <benchmark/benchmark.h>

#include <array>
#include <random>

#include "ukfpano/filter/models.hpp"
#include "ukfpano/filter/quaternion.hpp"
#include "ukfpano/filter/ukf.hpp"
#include "ukfpano/render/gpu_renderer.hpp"
#include "ukfpano/sim/procedural_world.hpp"
#include "ukfpano/sim/synth.hpp"

namespace {

using namespace ukfpano;

template <int N>
void ukfStep(benchmark::State& state) {
  using Ukf = QuaternionUkf<N>;
  Ukf ukf(AttitudeState{}, Ukf::Cov::Identity() * 1e-3);
  const typename Ukf::Cov Q = Ukf::Cov::Identity() * 1e-6;
  const Mat3 R = Mat3::Identity() * 1e-2;
  const Vec3 gyro(0.3, -0.2, 0.5), accel(0.05, -0.02, 0.99);
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        ukf.predict(Q, [&](const AttitudeState& x) { return processModel(x, gyro, 0.01); }));
    const auto m = ukf.predictMeasurement([](const AttitudeState& x) { return gravityModel(x); });
    benchmark::DoNotOptimize(ukf.update(m, accel, R));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(ukfStep<3>)->Name("UkfStep/3d");
BENCHMARK(ukfStep<6>)->Name("UkfStep/6d_bias");

template <int N>
void ukfPredict(benchmark::State& state) {
  using Ukf = QuaternionUkf<N>;
  Ukf ukf(AttitudeState{}, Ukf::Cov::Identity() * 1e-3);
  const typename Ukf::Cov Q = Ukf::Cov::Identity() * 1e-6;
  const Vec3 gyro(0.3, -0.2, 0.5);
  for (auto _ : state)  // sigma points, process model, iterative mean, covariance
    benchmark::DoNotOptimize(
        ukf.predict(Q, [&](const AttitudeState& x) { return processModel(x, gyro, 0.01); }));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(ukfPredict<3>)->Name("UkfPredict/3d");
BENCHMARK(ukfPredict<6>)->Name("UkfPredict/6d_bias");

/// The 2N sigma points of a 3-D error state: Cholesky of N P, then q * Exp(+-column).
void sigmaPoints(benchmark::State& state) {
  const Mat3 P = Mat3::Identity() * 1e-3 + Mat3::Constant(1e-5);
  const Quat q(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()));
  std::array<Quat, 6> sigma;
  for (auto _ : state) {
    const Mat3 S = Eigen::LLT<Mat3>(3.0 * P).matrixL();
    for (int j = 0; j < 3; ++j) {
      sigma[j] = boxplus(q, S.col(j));
      sigma[j + 3] = boxplus(q, -S.col(j));
    }
    benchmark::DoNotOptimize(sigma);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(sigmaPoints)->Name("SigmaPoints/3d");

void quaternionMean(benchmark::State& state) {
  const int n = int(state.range(0));
  std::mt19937 rng(3);
  std::normal_distribution<double> d(0.0, 0.05);
  std::vector<Quat> qs;
  for (int i = 0; i < n; ++i) qs.push_back(expMap(Vec3(d(rng), d(rng), d(rng))));
  const std::vector<double> w(std::size_t(n), 1.0 / n);
  for (auto _ : state) benchmark::DoNotOptimize(iterativeMean(qs, w, qs.front()));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(quaternionMean)->Name("QuaternionMean")->Arg(6)->Arg(12)->Arg(100);

void expLog(benchmark::State& state) {
  const Vec3 v(0.01, -0.02, 0.03);
  for (auto _ : state) benchmark::DoNotOptimize(logMap(expMap(v)));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(expLog)->Name("ExpLogRoundTrip");

/// One GpuRenderer::render of 100 frames into 1024x512 (upload, dispatch, readback).
void shaderDispatch(benchmark::State& state) {
  static render::VulkanContext ctx;
  const Rgba8Image world = sim::proceduralWorld(1024);
  sim::SynthJob s;
  s.camera = render::defaultPinhole();
  s.world = &world;
  s.supersample = 1;
  for (int k = 0; k < 100; ++k) {
    const float yaw = 0.0628f * float(k);
    s.R_world_cam.push_back(
        glm::mat3(std::cos(yaw), std::sin(yaw), 0, -std::sin(yaw), std::cos(yaw), 0, 0, 0, 1));
    s.ts.push_back(k);
  }
  const FrameStack frames = sim::synthesizeCpu(s);
  render::CompositeJob job;
  job.pano = {1024, 512};
  job.camera = s.camera;
  job.frames = &frames;
  job.R_world_cam = s.R_world_cam;
  for (std::uint32_t k = 0; k < 100; ++k) job.frame_index.push_back(k);
  render::GpuRenderer gpu(ctx);
  gpu.render(job, job.fullRegion());  // pipeline compilation
  std::uint64_t samples = 0;
  for (auto _ : state) {
    render::RenderStats st;
    benchmark::DoNotOptimize(gpu.render(job, job.fullRegion(), &st));
    samples += st.samples;
  }
  state.counters["samples_per_s"] =
      benchmark::Counter(double(samples), benchmark::Counter::kIsRate);
  state.SetLabel(ctx.deviceName());
}
BENCHMARK(shaderDispatch)->Name("ShaderDispatch/100frames_1024x512")->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
