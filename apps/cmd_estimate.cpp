#include <cstdio>

#include "commands.hpp"
#include "inputs.hpp"
#include "rpy_plot.hpp"
#include "ukfpano/filter/calibration.hpp"
#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/io/atomic_file.hpp"
#include "ukfpano/io/csv.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/io/imu_formats.hpp"
#include "ukfpano/io/json_io.hpp"
#include "ukfpano/io/mat_loader.hpp"

namespace ukfpano::app {
namespace {

struct EstimateArgs {
  std::string imu, vicon, calib, params, out, metrics, plot;
  std::string mode = "ukf";
  std::string smooth = "on";
};

int runEstimate(const EstimateArgs& a) {
  const Calibration cal = calibrationOrDefault(a.calib);
  const FilterParams params = filterParamsOrDefault(a.params);
  const FilterMode mode = a.mode == "predict" ? FilterMode::kPredict : FilterMode::kUkf;
  const PreparedImu imu = io::loadPreparedImu(a.imu, cal);
  std::vector<FaultInterval> faults = imu.faults;
  RotationLog vicon;
  if (!a.vicon.empty()) vicon = io::loadViconChecked(a.vicon, faults);
  const double t0 = imu.samples.front().t;
  printFaultSummary(a.imu, faults, t0);

  const Smoothing smoothing = smoothingOption(a.smooth);
  const FilterResult result = runFilter(imu, params, mode, smoothing);
  const RotationLog estimate = result.asRotationLog();
  nlohmann::json metrics = {{"mode", modeName(mode)},
                            {"smoothing", smoothingName(result.smoothing)},
                            {"imu", a.imu},
                            {"samples", result.t.size()},
                            {"bias_state", params.bias_state},
                            {"updates", result.updates},
                            {"rejected_updates", result.rejected_updates},
                            {"numerical_resets", result.numerical_resets},
                            {"faults", io::toJson(faults)}};
  if (imu.static_interval)
    metrics["static_interval_s"] = {imu.static_interval->t_start - t0,
                                    imu.static_interval->t_end - t0};
  std::optional<Metrics> m;
  double lag = 0.0;
  if (!a.vicon.empty()) {
    double corr = 0.0;
    lag = estimateViconLag(imu.samples, vicon, 1.0, &corr);
    m = evaluate(estimate, vicon, {.vicon_lag_s = lag});
    if (!m) throw io::InputError(a.vicon, "no valid Vicon frame overlaps the IMU recording");
    metrics.update(io::toJson(*m));
    metrics["vicon"] = a.vicon;
    metrics["vicon_lag_s"] = lag;
    metrics["vicon_lag_correlation"] = corr;
    std::fprintf(stderr,
                 "%s%s vs Vicon: geodesic mean %.2f deg (tilt %.2f, heading %.2f), RMS %.2f, max "
                 "%.2f; roll/pitch/yaw RMS %.2f/%.2f/%.2f deg (lag %+.3f s, %zu frames, %zu "
                 "skipped)\n",
                 modeName(mode), result.smoothing == Smoothing::kRts ? " smoothed" : "",
                 m->geodesic_mean_deg, m->tilt_mean_deg, m->heading_mean_deg, m->geodesic_rms_deg,
                 m->geodesic_max_deg, m->roll_rms_deg, m->pitch_rms_deg, m->yaw_rms_deg, lag,
                 m->frames_evaluated, m->frames_skipped);
  }
  // Everything computed: now write the outputs (each atomically).
  io::writeRotationCsv(a.out, estimate);
  std::fprintf(stderr, "wrote %s (%zu rows)\n", a.out.c_str(), estimate.size());
  if (!a.plot.empty()) {
    const FilterMode other_mode =
        mode == FilterMode::kUkf ? FilterMode::kPredict : FilterMode::kUkf;
    const RotationLog other_log = runFilter(imu, params, other_mode, smoothing).asRotationLog();
    const double heading = headingRad(m);
    std::vector<PlotSeries> series;
    if (!a.vicon.empty()) series.push_back({"Vicon", &vicon, -lag, 0.0});
    const RotationLog& ukf_log = mode == FilterMode::kUkf ? estimate : other_log;
    const RotationLog& pred_log = mode == FilterMode::kUkf ? other_log : estimate;
    series.push_back({"gyro only", &pred_log, 0.0, heading});
    series.push_back({"UKF", &ukf_log, 0.0, heading});
    writeRpyPlot(a.plot, std::filesystem::path(a.imu).filename().string(), series, t0);
    std::fprintf(stderr, "wrote %s\n", a.plot.c_str());
  }
  if (!a.metrics.empty()) {
    io::writeTextAtomically(a.metrics, metrics.dump(2) + "\n");
    std::fprintf(stderr, "wrote %s\n", a.metrics.c_str());
  }
  return kExitOk;
}

}  // namespace

Action addEstimateCommand(CLI::App& app) {
  auto args = std::make_shared<EstimateArgs>();
  CLI::App* c = app.add_subcommand("estimate", "Estimate orientation from an IMU log");
  c->add_option("--imu", args->imu, kImuFormatsHelp)->required();
  c->add_option("--vicon", args->vicon, "viconRotN.mat ground truth: adds accuracy to the metrics");
  c->add_option("--calib", args->calib,
                "calibration JSON (default: the shipped one, learned on sets 1-9)");
  c->add_option("--params", args->params,
                "filter parameters JSON (default: the shipped tuned ones)");
  c->add_option("--mode", args->mode, "ukf or predict (gyro integration only)")
      ->check(CLI::IsMember({"ukf", "predict"}));
  addSmoothOption(*c, args->smooth);
  c->add_option("--out", args->out, "output CSV t,qw,qx,qy,qz (body -> world)")->required();
  c->add_option("--metrics", args->metrics, "metrics JSON (accuracy needs --vicon)");
  c->add_option("--plot", args->plot, "roll/pitch/yaw plot (PNG)");
  return [args] { return runEstimate(*args); };
}

}  // namespace ukfpano::app
