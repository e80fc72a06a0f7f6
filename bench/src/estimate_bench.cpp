#include "ukfpano/bench/estimate_bench.hpp"

#include <time.h>

#include <algorithm>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/filter/calibration.hpp"
#include "ukfpano/filter/estimator.hpp"
#include "ukfpano/filter/prepare.hpp"
#include "ukfpano/filter/smoother.hpp"
#include "ukfpano/io/imu_formats.hpp"
#include "ukfpano/io/json_io.hpp"
#include "ukfpano/io/mat_loader.hpp"
#include "ukfpano/sim/imu_simulator.hpp"

namespace ukfpano::bench {
namespace {

using nlohmann::json;

struct Figure {
  double median, min, max;
  double cpu_median;  ///< samples per second of this thread's CPU time
};

/// CPU time of the calling thread (s): on a machine shared with other work, the rate per
/// CPU second is what one core does, while wall-clock rates fall with the load.
double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

Figure timeRuns(const PreparedImu& imu, const FilterParams& p, FilterMode mode, Smoothing smoothing,
                int repeats) {
  std::vector<double> rates, cpu_rates;
  runFilter(imu, p, mode, smoothing);  // warm-up
  for (int r = 0; r < repeats; ++r) {
    const double cpu0 = threadCpuSeconds();
    const Stopwatch t0;
    const FilterResult res = runFilter(imu, p, mode, smoothing);
    const double n = static_cast<double>(res.t.size());
    rates.push_back(n / t0.seconds());
    cpu_rates.push_back(n / (threadCpuSeconds() - cpu0));
  }
  std::sort(rates.begin(), rates.end());
  std::sort(cpu_rates.begin(), cpu_rates.end());
  return {rates[rates.size() / 2], rates.front(), rates.back(), cpu_rates[cpu_rates.size() / 2]};
}

/// "CPU MODEL (N threads)" from /proc/cpuinfo, for the report.
std::string machineName() {
  std::ifstream in("/proc/cpuinfo");
  std::string line, model = "unknown CPU";
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  return model + " (" + std::to_string(std::thread::hardware_concurrency()) + " threads, one used)";
}

/// The filter variants on one recording, appended to `results`: the causal ones, the smoothed
/// ones (filter + backward pass), or both.
enum class Variants { kAll, kCausal, kSmoothed };
void timeVariants(const std::string& workload, const PreparedImu& imu, int repeats, json& results,
                  const std::function<void(const json&)>& row, Variants which = Variants::kAll) {
  FilterParams p;  // shipped
  struct Variant {
    const char* name;
    bool bias;
    FilterMode mode;
    Smoothing smoothing;
  };
  for (const Variant v : {Variant{"ukf_bias_state", true, FilterMode::kUkf, Smoothing::kOff},
                          Variant{"ukf_3d", false, FilterMode::kUkf, Smoothing::kOff},
                          Variant{"ukf_bias_state_rts", true, FilterMode::kUkf, Smoothing::kRts},
                          Variant{"ukf_3d_rts", false, FilterMode::kUkf, Smoothing::kRts},
                          Variant{"predict", false, FilterMode::kPredict, Smoothing::kOff}}) {
    const bool smoothed = v.smoothing == Smoothing::kRts;
    if ((which == Variants::kCausal && smoothed) || (which == Variants::kSmoothed && !smoothed))
      continue;
    p.bias_state = v.bias;
    const Figure f = timeRuns(imu, p, v.mode, v.smoothing, repeats);
    results.push_back({{"workload", workload},
                       {"variant", v.name},
                       {"samples", imu.samples.size()},
                       {"samples_per_s_median", f.median},
                       {"samples_per_s_min", f.min},
                       {"samples_per_s_max", f.max},
                       {"samples_per_cpu_s_median", f.cpu_median}});
    if (row) row(results.back());
  }
}

/// The preparation of a file's samples before the filter (static start, bias, stuck channels:
/// prepareImu or prepareCalibratedImu, what io::loadPreparedImu does after reading), timed as
/// the variants are: a row with variant "prepare", so that preparation plus a variant is the
/// whole path of `ukfpano estimate` (and of the Python module's estimate) after the reading.
void timePreparation(const std::string& workload, const std::filesystem::path& path, int repeats,
                     json& results, const std::function<void(const json&)>& row) {
  const bool raw = io::detectImuFormat(path) == io::ImuFileFormat::kEse650Mat;
  const RawImuLog counts = raw ? io::loadEse650Imu(path) : RawImuLog{};
  const ImuLog log = raw ? ImuLog{} : io::loadImuAnyFormat(path);
  const auto prepare = [&] {
    return raw ? prepareImu(counts, Calibration::shipped()) : prepareCalibratedImu(log);
  };
  const double n = static_cast<double>(raw ? counts.size() : log.size());
  std::vector<double> rates, cpu_rates;
  prepare();  // warm-up
  for (int r = 0; r < repeats; ++r) {
    const double cpu0 = threadCpuSeconds();
    const Stopwatch t0;
    prepare();
    rates.push_back(n / t0.seconds());
    cpu_rates.push_back(n / (threadCpuSeconds() - cpu0));
  }
  std::sort(rates.begin(), rates.end());
  std::sort(cpu_rates.begin(), cpu_rates.end());
  results.push_back({{"workload", workload},
                     {"variant", "prepare"},
                     {"samples", static_cast<std::size_t>(n)},
                     {"samples_per_s_median", rates[rates.size() / 2]},
                     {"samples_per_s_min", rates.front()},
                     {"samples_per_s_max", rates.back()},
                     {"samples_per_cpu_s_median", cpu_rates[cpu_rates.size() / 2]}});
  if (row) row(results.back());
}

}  // namespace

json estimateBenchmark(const EstimateBenchOptions& a, const std::function<void(const json&)>& row) {
  json results = json::array();
  if (!a.ese650.empty()) {
    // The real recordings, each filtered whole (1 warm-up + repeats).
    for (int n = 1; n <= 13; ++n) {
      const auto file = a.ese650 / "imu" / ("imuRaw" + std::to_string(n) + ".mat");
      timeVariants("ese650 imuRaw" + std::to_string(n),
                   prepareImu(io::loadEse650Imu(file), Calibration::shipped()), a.repeats, results,
                   row);
    }
  }
  if (!a.imu.empty()) {
    const std::string workload = "file " + a.imu.filename().string();
    timePreparation(workload, a.imu, a.repeats, results, row);
    timeVariants(workload, io::loadPreparedImu(a.imu, Calibration::shipped()), a.repeats, results,
                 row);
  }
  sim::SimulatorOptions so;
  so.duration_s = a.samples / so.rate_hz;
  const sim::SimulatedRecording recording = sim::simulateImu(so);
  PreparedImu imu = prepareImu(recording.raw, so.sensor);
  timeVariants("simulated", imu, a.repeats, results, row, Variants::kCausal);
  // The smoothed variants on the recording's first smooth_samples samples (memory).
  const auto keep = static_cast<std::size_t>(std::min(a.smooth_samples, a.samples));
  if (imu.samples.size() > keep) {
    imu.samples.resize(keep);
    if (!imu.fault_mask.empty()) imu.fault_mask.resize(keep);
  }
  timeVariants("simulated", imu, a.repeats, results, row, Variants::kSmoothed);
  return {{"benchmark", "estimate"},
          {"workload",
           "simulated 100 Hz recording (and the ESE650 sets with --ese650), one thread; the *_rts "
           "variants filter and smooth (forward and backward pass), memory linear in the samples"},
          {"smoother_bytes_per_sample",
           {{"ukf_3d", OrientationSmoother::bytesPerSample({.bias_state = false})},
            {"ukf_bias_state", OrientationSmoother::bytesPerSample({.bias_state = true})}}},
          {"machine", machineName()},
          {"repeats", a.repeats},
          {"warmup_runs", 1},
          {"results", results}};
}

}  // namespace ukfpano::bench
