#include <cstdio>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "inputs.hpp"
#include "ukfpano/filter/calibration.hpp"
#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/io/csv.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/io/imu_formats.hpp"
#include "ukfpano/io/json_io.hpp"
#include "ukfpano/io/mat_loader.hpp"

namespace ukfpano::app {
namespace {

struct EvaluateArgs {
  std::string rotations, vicon, imu;
  std::optional<double> lag_s;
};

/// Scores any orientation estimate (ours or another tool's) with exactly the rules of
/// `estimate --vicon`: Vicon faults marked invalid, lag from the IMU, heading aligned once.
int runEvaluate(const EvaluateArgs& a) {
  const RotationLog estimate = io::loadRotationCsv(a.rotations);
  std::vector<FaultInterval> faults;
  const RotationLog vicon = io::loadViconChecked(a.vicon, faults);
  double lag = a.lag_s.value_or(0.0);
  if (!a.lag_s && !a.imu.empty())
    lag = estimateViconLag(io::loadPreparedImu(a.imu, Calibration::shipped()).samples, vicon, 1.0);
  const auto m = evaluate(estimate, vicon, {.vicon_lag_s = lag});
  if (!m) throw io::InputError(a.vicon, "no valid Vicon frame overlaps the estimate");
  nlohmann::json j = io::toJson(*m);
  j["vicon_lag_s"] = lag;
  j["rotations"] = a.rotations;
  j["vicon"] = a.vicon;
  std::printf("%s\n", j.dump(2).c_str());
  return kExitOk;
}

struct ExportArgs {
  std::string imu, calib, out;
  bool datasheet = false;
};

int runExport(const ExportArgs& a) {
  const Calibration cal = a.datasheet ? Calibration::datasheet() : calibrationOrDefault(a.calib);
  const PreparedImu imu = io::loadPreparedImu(a.imu, cal);
  io::writeImuCsv(a.out, imu.samples);
  std::fprintf(stderr, "wrote %s: %zu samples, %s calibration\n", a.out.c_str(), imu.samples.size(),
               a.datasheet ? "datasheet" : "learned");
  return kExitOk;
}

}  // namespace

Action addEvaluateCommand(CLI::App& app) {
  auto a = std::make_shared<EvaluateArgs>();
  CLI::App* c = app.add_subcommand(
      "evaluate", "Score an orientation CSV (any tool's) against Vicon, as estimate does");
  c->add_option("--rotations", a->rotations, "orientation CSV t,qw,qx,qy,qz")->required();
  c->add_option("--vicon", a->vicon, "viconRotN.mat")->required();
  c->add_option(
      "--imu", a->imu,
      std::string("IMU log: estimates the Vicon lag as estimate does; ") + kImuFormatsHelp);
  c->add_option("--lag", a->lag_s, "Vicon lag in seconds (instead of --imu)");
  return [a] { return runEvaluate(*a); };
}

Action addExportImuCommand(CLI::App& app) {
  auto a = std::make_shared<ExportArgs>();
  CLI::App* c = app.add_subcommand(
      "export-imu", "Write the calibrated IMU stream as CSV t,gx,gy,gz,ax,ay,az (rad/s, m/s^2)");
  c->add_option("--imu", a->imu, kImuFormatsHelp)->required();
  c->add_option("--calib", a->calib, "calibration JSON (default: the shipped learned one)");
  c->add_flag("--datasheet", a->datasheet, "use the datasheet calibration instead");
  c->add_option("--out", a->out, "CSV to write")->required();
  return [a] { return runExport(*a); };
}

}  // namespace ukfpano::app
