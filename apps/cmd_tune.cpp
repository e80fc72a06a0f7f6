#include <cstdio>

#include "commands.hpp"
#include "inputs.hpp"
#include "ukfpano/filter/tuning.hpp"
#include "ukfpano/io/atomic_file.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/io/json_io.hpp"

namespace ukfpano::app {
namespace {

struct TuneArgs {
  std::vector<std::string> imu, vicon;
  std::string calib, start, out, loo;
  std::string bias_state = "true";
  bool smooth = false;
  int passes = 3;
};

void progress(const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); }

nlohmann::json looJson(const std::vector<LeaveOneOutEntry>& entries) {
  nlohmann::json sets = nlohmann::json::array();
  double sum = 0, worst = 0, pred_sum = 0, smooth_sum = 0, smooth_worst = 0;
  for (const auto& e : entries) {
    sets.push_back({{"name", e.name},
                    {"vicon_lag_s", e.vicon_lag_s},
                    {"ukf", io::toJson(e.ukf)},
                    {"smoothed", io::toJson(e.smoothed)},
                    {"predict", io::toJson(e.predict)},
                    {"params", io::toJson(e.params)}});
    sum += e.ukf.geodesic_mean_deg;
    pred_sum += e.predict.geodesic_mean_deg;
    worst = std::max(worst, e.ukf.geodesic_mean_deg);
    smooth_sum += e.smoothed.geodesic_mean_deg;
    smooth_worst = std::max(smooth_worst, e.smoothed.geodesic_mean_deg);
  }
  const double n = static_cast<double>(entries.size());
  return {{"sets", sets},
          {"ukf_geodesic_mean_deg", sum / n},
          {"ukf_worst_set_geodesic_mean_deg", worst},
          {"smoothed_geodesic_mean_deg", smooth_sum / n},
          {"smoothed_worst_set_geodesic_mean_deg", smooth_worst},
          {"predict_geodesic_mean_deg", pred_sum / n}};
}

int runTune(const TuneArgs& a) {
  if (a.imu.size() != a.vicon.size() || a.imu.size() < 2)
    throw io::InputError(a.imu.empty() ? "--imu" : a.imu.front(),
                         "give at least two --imu files, each with its --vicon");
  FilterParams start = filterParamsOrDefault(a.start);
  start.bias_state = a.bias_state == "true";
  std::vector<TrainingSet> sets;
  for (std::size_t i = 0; i < a.imu.size(); ++i)
    sets.push_back(loadTrainingSet(a.imu[i], a.vicon[i]));
  const TuningOptions options{.passes = a.passes,
                              .progress = progress,
                              .smoothing = a.smooth ? Smoothing::kRts : Smoothing::kOff};
  if (!a.loo.empty()) {
    const auto entries = leaveOneOut(sets, start, options);
    // Filtered, then smoothed: geodesic mean split into tilt and heading, roll/pitch/yaw RMS.
    std::fprintf(stderr, "%-6s %5s %5s %5s %5s %5s %5s | %5s %5s %5s %5s %5s %5s | %5s\n", "set",
                 "mean", "tilt", "head", "roll", "pitch", "yaw", "mean", "tilt", "head", "roll",
                 "pitch", "yaw", "gyro");
    for (const auto& e : entries) {
      auto row = [](const Metrics& m) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "%5.2f %5.2f %5.2f %5.2f %5.2f %5.2f", m.geodesic_mean_deg,
                      m.tilt_mean_deg, m.heading_mean_deg, m.roll_rms_deg, m.pitch_rms_deg,
                      m.yaw_rms_deg);
        return std::string(buf);
      };
      std::fprintf(stderr, "%-6s %s | %s | %5.2f\n", e.name.c_str(), row(e.ukf).c_str(),
                   row(e.smoothed).c_str(), e.predict.geodesic_mean_deg);
    }
    const nlohmann::json j = looJson(entries);
    std::fprintf(
        stderr,
        "leave-one-out mean geodesic error: UKF %.2f deg (worst set %.2f), smoothed %.2f deg "
        "(worst set %.2f), gyro only %.2f deg\n",
        j["ukf_geodesic_mean_deg"].get<double>(),
        j["ukf_worst_set_geodesic_mean_deg"].get<double>(),
        j["smoothed_geodesic_mean_deg"].get<double>(),
        j["smoothed_worst_set_geodesic_mean_deg"].get<double>(),
        j["predict_geodesic_mean_deg"].get<double>());
    io::writeTextAtomically(a.loo, j.dump(2) + "\n");
    std::fprintf(stderr, "wrote %s\n", a.loo.c_str());
  }
  if (!a.out.empty()) {
    const Calibration cal = calibrationOrDefault(a.calib);
    std::vector<EvaluationSet> eval;
    for (const TrainingSet& s : sets) eval.push_back(prepareEvaluationSet(s, cal));
    const TuningResult r = tuneFilter(eval, start, options);
    io::writeTextAtomically(a.out, io::toJson(r.params).dump(2) + "\n");
    std::fprintf(stderr, "wrote %s (objective %.3f deg after %d runs)\n", a.out.c_str(),
                 r.objective, r.evaluations);
  }
  return kExitOk;
}

}  // namespace

Action addTuneCommand(CLI::App& app) {
  auto args = std::make_shared<TuneArgs>();
  CLI::App* c = app.add_subcommand("tune", "Tune Q, R and the adaptive-R parameters against Vicon");
  c->add_option("--imu", args->imu, "imuRawN.mat, repeatable")->required();
  c->add_option("--vicon", args->vicon, "viconRotN.mat, one per --imu")->required();
  c->add_option("--calib", args->calib, "calibration JSON for --out (default: shipped)");
  c->add_option("--start", args->start, "starting parameters JSON (default: shipped)");
  c->add_option("--bias-state", args->bias_state, "estimate gyro bias in the state (6-D)")
      ->check(CLI::IsMember({"true", "false"}));
  c->add_flag("--smooth", args->smooth,
              "tune for the smoothed estimate (the RTS smoother's error) instead of the "
              "filter's");
  c->add_option("--passes", args->passes, "coordinate-descent sweeps")->check(CLI::Range(1, 10));
  c->add_option("--out", args->out, "tuned parameters JSON (tuned on all given sets)");
  c->add_option("--loo", args->loo,
                "leave-one-out report JSON: calibration and tuning without each set");
  return [args] {
    if (args->out.empty() && args->loo.empty())
      throw io::InputError("--out", "nothing to do: give --out and/or --loo");
    return runTune(*args);
  };
}

}  // namespace ukfpano::app
