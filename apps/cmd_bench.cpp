#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "bench_render.hpp"
#include "commands.hpp"
#include "inputs.hpp"
#include "ukfpano/filter/estimator.hpp"
#include "ukfpano/filter/simulator.hpp"
#include "ukfpano/io/json_io.hpp"

namespace ukfpano::app {
namespace {

struct BenchArgs {
  bool json = false;
  double samples = 1e7;
  int repeats = 3;
  std::string ese650;  ///< dataset folder: also time the real recordings
};

struct Figure {
  double median, min, max;
};

Figure timeRuns(const PreparedImu& imu, const FilterParams& p, FilterMode mode, int repeats) {
  std::vector<double> rates;
  runFilter(imu, p, mode);  // warm-up
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    const FilterResult res = runFilter(imu, p, mode);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rates.push_back(static_cast<double>(res.t.size()) / s);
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
void timeVariants(const std::string& workload, const PreparedImu& imu, int repeats, bool json,
                  nlohmann::json& results) {
  FilterParams p = io::defaultFilterParams();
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
    if (!json)
      std::printf("%-22s %-16s %10zu samples  %12.0f samples/s (min %.0f, max %.0f)\n",
                  workload.c_str(), v.name, imu.samples.size(), f.median, f.min, f.max);
  }
}

int runBenchEstimate(const BenchArgs& a) {
  nlohmann::json results = nlohmann::json::array();
  if (!a.ese650.empty()) {
    // The real recordings, each filtered whole (1 warm-up + repeats).
    for (int n = 1; n <= 13; ++n) {
      const auto file =
          std::filesystem::path(a.ese650) / "imu" / ("imuRaw" + std::to_string(n) + ".mat");
      timeVariants("ese650 imuRaw" + std::to_string(n), loadImu(file, io::defaultCalibration()),
                   a.repeats, a.json, results);
    }
  }
  SimulatorOptions so;
  so.duration_s = a.samples / so.rate_hz;
  const SimulatedRecording sim = simulateImu(so);
  timeVariants("simulated", prepareImu(sim.raw, so.sensor), a.repeats, a.json, results);
  if (a.json) {
    const nlohmann::json out = {{"benchmark", "estimate"},
                                {"workload",
                                 "simulated 100 Hz recording (and the ESE650 sets "
                                 "with --ese650), one thread"},
                                {"machine", machineName()},
                                {"repeats", a.repeats},
                                {"warmup_runs", 1},
                                {"results", results}};
    std::printf("%s\n", out.dump(2).c_str());
  }
  return kExitOk;
}

}  // namespace

Action addBenchCommand(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks (figures, not tests)");
  bench->require_subcommand(1);
  CLI::App* est = bench->add_subcommand("estimate", "UKF and prediction throughput, one core");
  est->add_flag("--json", args->json, "machine-readable output");
  est->add_option("--samples", args->samples, "length of the simulated recording")
      ->check(CLI::Range(1e3, 1e8));
  est->add_option("--ese650", args->ese650, "dataset folder (ese650/): also time imuRaw1-13");
  est->add_option("--repeats", args->repeats, "timed runs after one warm-up")
      ->check(CLI::Range(1, 100));
  auto render_args = std::make_shared<BenchRenderArgs>();
  CLI::App* ren = bench->add_subcommand(
      "render", "Stitching throughput: GPU path and CPU reference on the same frames");
  addBenchRenderOptions(*ren, *render_args);
  return [args, render_args, est] {
    return est->parsed() ? runBenchEstimate(*args) : runBenchRender(*render_args);
  };
}

}  // namespace ukfpano::app
