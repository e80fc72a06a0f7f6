#include "ukfpano/filter/tuning.hpp"

#include <cmath>
#include <limits>

#include "ukfpano/core/ensure.hpp"

namespace ukfpano {

Metrics evaluateSet(const EvaluationSet& s, const FilterParams& params, FilterMode mode,
                    Smoothing smoothing) {
  const FilterResult r = runFilter(s.imu, params, mode, smoothing);
  const auto m = evaluate(r.asRotationLog(), s.vicon, {.vicon_lag_s = s.vicon_lag_s});
  UKFPANO_ENSURE(m.has_value());
  return *m;
}

EvaluationSet prepareEvaluationSet(const TrainingSet& set, const Calibration& calibration) {
  EvaluationSet e{set.name, prepareImu(set.imu, calibration), set.vicon, 0.0};
  e.vicon_lag_s = estimateViconLag(e.imu.samples, e.vicon, 1.0);
  return e;
}

double tuningObjective(std::span<const EvaluationSet> sets, const FilterParams& params,
                       Smoothing smoothing) {
  double total = 0.0;
  for (const EvaluationSet& s : sets) {
    const Metrics m = evaluateSet(s, params, FilterMode::kUkf, smoothing);
    total += m.geodesic_mean_deg + m.roll_rms_deg + m.pitch_rms_deg;
  }
  return total / static_cast<double>(sets.size());
}

TuningResult tuneFilter(std::span<const EvaluationSet> sets, const FilterParams& start,
                        const TuningOptions& options) {
  UKFPANO_ENSURE(!sets.empty());
  TuningResult best{start, tuningObjective(sets, start, options.smoothing), 1};
  constexpr double kFactors[] = {4.0, 2.0, 1.4142135623730951};
  for (int pass = 0; pass < options.passes; ++pass) {
    const double f = kFactors[std::min(pass, 2)];
    for (const FilterParamField& field : kFilterParamFields) {
      if (!field.tuned) continue;
      for (double step : {f, 1.0 / f}) {
        // Keep moving in a direction while it helps.
        for (;;) {
          FilterParams trial = best.params;
          trial.*field.number *= step;
          const double obj = tuningObjective(sets, trial, options.smoothing);
          ++best.evaluations;
          if (obj >= best.objective - 1e-9) break;
          best.params = trial;
          best.objective = obj;
        }
      }
    }
    if (options.progress)
      options.progress("tune: sweep " + std::to_string(pass + 1) + "/" +
                       std::to_string(options.passes) + ", objective " +
                       std::to_string(best.objective) + " deg, " +
                       std::to_string(best.evaluations) + " runs");
  }
  return best;
}

std::vector<LeaveOneOutEntry> leaveOneOut(std::span<const TrainingSet> sets,
                                          const FilterParams& start, const TuningOptions& options) {
  UKFPANO_ENSURE(sets.size() >= 2);
  std::vector<LeaveOneOutEntry> out;
  for (std::size_t held = 0; held < sets.size(); ++held) {
    std::vector<TrainingSet> train;
    for (std::size_t i = 0; i < sets.size(); ++i)
      if (i != held) train.push_back(sets[i]);
    const Calibration cal = learnCalibration(train);
    std::vector<EvaluationSet> train_eval;
    for (const TrainingSet& t : train) train_eval.push_back(prepareEvaluationSet(t, cal));
    const TuningResult tuned =
        tuneFilter(train_eval, start,
                   {.passes = options.passes, .progress = {}, .smoothing = options.smoothing});
    const EvaluationSet test = prepareEvaluationSet(sets[held], cal);
    out.push_back({sets[held].name, evaluateSet(test, tuned.params, FilterMode::kUkf),
                   evaluateSet(test, tuned.params, FilterMode::kUkf, Smoothing::kRts),
                   evaluateSet(test, tuned.params, FilterMode::kPredict), tuned.params,
                   test.vicon_lag_s});
    if (options.progress)
      options.progress("loo: " + sets[held].name + " geodesic mean " +
                       std::to_string(out.back().ukf.geodesic_mean_deg) + " deg");
  }
  return out;
}

}  // namespace ukfpano
