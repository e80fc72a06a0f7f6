#include "ukfpano/bench/estimate_bench.hpp"

#include <algorithm>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/filter/calibration.hpp"
#include "ukfpano/filter/estimator.hpp"
#include "ukfpano/io/json_io.hpp"
#include "ukfpano/io/mat_loader.hpp"
#include "ukfpano/sim/imu_simulator.hpp"

namespace ukfpano::bench {
namespace {

using nlohmann::json;

struct Figure {
  double median, min, max;
};

Figure timeRuns(const PreparedImu& imu, const FilterParams& p, FilterMode mode, int repeats) {
  std::vector<double> rates;
  runFilter(imu, p, mode);  // warm-up
  for (int r = 0; r < repeats; ++r) {
    const Stopwatch t0;
    const FilterResult res = runFilter(imu, p, mode);
    rates.push_back(static_cast<double>(res.t.size()) / t0.seconds());
  }
  std::sort(rates.begin(), rates.end());
  return {rates[rates.size() / 2], rates.front(), rates.back()};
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

/// The three filter variants on one recording, appended to `results`.
void timeVariants(const std::string& workload, const PreparedImu& imu, int repeats, json& results,
                  const std::function<void(const json&)>& row) {
  FilterParams p;  // shipped
  struct Variant {
    const char* name;
    bool bias;
    FilterMode mode;
  };
  for (const Variant v : {Variant{"ukf_bias_state", true, FilterMode::kUkf},
                          Variant{"ukf_3d", false, FilterMode::kUkf},
                          Variant{"predict", false, FilterMode::kPredict}}) {
    p.bias_state = v.bias;
    const Figure f = timeRuns(imu, p, v.mode, repeats);
    results.push_back({{"workload", workload},
                       {"variant", v.name},
                       {"samples", imu.samples.size()},
                       {"samples_per_s_median", f.median},
                       {"samples_per_s_min", f.min},
                       {"samples_per_s_max", f.max}});
    if (row) row(results.back());
  }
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
  sim::SimulatorOptions so;
  so.duration_s = a.samples / so.rate_hz;
  const sim::SimulatedRecording recording = sim::simulateImu(so);
  timeVariants("simulated", prepareImu(recording.raw, so.sensor), a.repeats, results, row);
  return {
      {"benchmark", "estimate"},
      {"workload", "simulated 100 Hz recording (and the ESE650 sets with --ese650), one thread"},
      {"machine", machineName()},
      {"repeats", a.repeats},
      {"warmup_runs", 1},
      {"results", results}};
}

}  // namespace ukfpano::bench
