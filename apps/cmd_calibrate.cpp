#include <cstdio>

#include "commands.hpp"
#include "inputs.hpp"
#include "ukfpano/io/atomic_file.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/io/json_io.hpp"

namespace ukfpano::app {
namespace {

struct CalibrateArgs {
  std::vector<std::string> imu, vicon;
  std::string out;
};

int runCalibrate(const CalibrateArgs& a) {
  if (a.imu.size() != a.vicon.size())
    throw io::InputError(a.imu.empty() ? "--imu" : a.imu.front(),
                         "give one --vicon per --imu (" + std::to_string(a.imu.size()) + " vs " +
                             std::to_string(a.vicon.size()) + ")");
  std::vector<TrainingSet> sets;
  for (std::size_t i = 0; i < a.imu.size(); ++i) {
    std::fprintf(stderr, "calibrate: loading %s + %s\n", a.imu[i].c_str(), a.vicon[i].c_str());
    sets.push_back(loadTrainingSet(a.imu[i], a.vicon[i]));
  }
  CalibrationReport report;
  const Calibration cal = learnCalibration(sets, &report);
  for (const auto& s : report.sets)
    std::fprintf(stderr, "  %-10s lag %+.4f s (corr %.3f), %zu gyro windows, %zu accel samples\n",
                 s.name.c_str(), s.lag_s, s.lag_correlation, s.gyro_windows, s.accel_samples);
  std::fprintf(stderr, "  residual RMS: gyro %.4f rad per window, accel %.4f g\n",
               report.gyro_residual_rms_rad, report.accel_residual_rms_g);
  nlohmann::json j = io::toJson(cal);
  nlohmann::json per = nlohmann::json::array();
  for (const auto& s : report.sets)
    per.push_back({{"name", s.name}, {"lag_s", s.lag_s}, {"lag_correlation", s.lag_correlation}});
  j["training_sets"] = per;
  io::writeTextAtomically(a.out, j.dump(2) + "\n");
  std::fprintf(stderr, "wrote %s\n", a.out.c_str());
  return kExitOk;
}

}  // namespace

Action addCalibrateCommand(CLI::App& app) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* c = app.add_subcommand("calibrate", "Learn IMU calibration from recordings with Vicon");
  c->add_option("--imu", args->imu, "imuRawN.mat, repeatable")->required();
  c->add_option("--vicon", args->vicon, "viconRotN.mat, one per --imu, same order")->required();
  c->add_option("--out", args->out, "calibration JSON to write")->required();
  return [args] { return runCalibrate(*args); };
}

}  // namespace ukfpano::app
