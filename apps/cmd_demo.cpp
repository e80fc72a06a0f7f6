#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "inputs.hpp"
#include "rpy_plot.hpp"
#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/filter/simulator.hpp"
#include "ukfpano/io/atomic_file.hpp"
#include "ukfpano/io/csv.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/io/json_io.hpp"

namespace ukfpano::app {
namespace {

struct DemoArgs {
  std::string out_dir = "ukfpano-demo";
  unsigned seed = 1;
};

int runDemo(const DemoArgs& a) {
  std::error_code ec;
  std::filesystem::create_directories(a.out_dir, ec);
  if (ec) throw io::InputError(a.out_dir, "cannot create output folder: " + ec.message());
  SimulatorOptions so;
  so.seed = a.seed;
  std::fprintf(stderr, "demo: simulating %.0f s of raw ESE650-format IMU data (seed %u)\n",
               so.duration_s, a.seed);
  const SimulatedRecording sim = simulateImu(so);
  const PreparedImu imu = prepareImu(sim.raw, so.sensor);
  const FilterParams params = io::defaultFilterParams();
  const FilterResult ukf = runFilter(imu, params, FilterMode::kUkf);
  const FilterResult pred = runFilter(imu, params, FilterMode::kPredict);
  const RotationLog ukf_log = ukf.asRotationLog();
  const RotationLog pred_log = pred.asRotationLog();
  const auto m_ukf = evaluate(ukf_log, sim.truth);
  const auto m_pred = evaluate(pred_log, sim.truth);
  if (!m_ukf || !m_pred) throw std::runtime_error("demo: evaluation failed");
  const std::filesystem::path dir(a.out_dir);
  io::writeRotationCsv(dir / "rot.csv", ukf_log);
  writeRpyPlot(dir / "rpy.png", "demo: simulated motion",
               {{"truth", &sim.truth},
                {"gyro only", &pred_log, 0, headingRad(m_pred)},
                {"UKF", &ukf_log, 0, headingRad(m_ukf)}},
               sim.raw.t.front());
  nlohmann::json j = {{"ukf", io::toJson(*m_ukf)},
                      {"predict", io::toJson(*m_pred)},
                      {"samples", ukf.t.size()},
                      {"faults", io::toJson(imu.faults)}};
  io::writeTextAtomically(dir / "metrics.json", j.dump(2) + "\n");
  std::printf("UKF: geodesic mean %.2f deg (gyro only %.2f deg) over %zu samples\n",
              m_ukf->geodesic_mean_deg, m_pred->geodesic_mean_deg, ukf.t.size());
  std::printf("wrote %s, %s, %s\n", (dir / "rot.csv").c_str(), (dir / "rpy.png").c_str(),
              (dir / "metrics.json").c_str());
  return kExitOk;
}

}  // namespace

Action addDemoCommand(CLI::App& app) {
  auto args = std::make_shared<DemoArgs>();
  CLI::App* c = app.add_subcommand(
      "demo", "Run the whole pipeline on built-in simulated data (no input files)");
  c->add_option("--out-dir", args->out_dir, "where to write rot.csv, rpy.png, metrics.json");
  c->add_option("--seed", args->seed, "simulation seed");
  return [args] { return runDemo(*args); };
}

}  // namespace ukfpano::app
