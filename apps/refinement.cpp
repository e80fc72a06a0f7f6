#include "refinement.hpp"

#include <cstdio>

#include "alignment.hpp"
#include "lens_calibration.hpp"
#include "render_setup.hpp"
#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/io/atomic_file.hpp"
#include "ukfpano/media/frame_source.hpp"

namespace ukfpano::app {

align::Registration refineWithProgress(const align::FrameDigest& frames,
                                       const render::CameraModel& camera, const RotationLog& prior,
                                       double time_offset_s,
                                       const std::vector<FaultInterval>& imu_faults,
                                       align::RegistrationOptions options) {
  const Stopwatch elapsed;
  int reported_quarter = -1;
  const char* reported_stage = "";
  // Quarters of each stage once the work has run for a second (short runs stay quiet).
  options.progress = [&](const char* stage, std::size_t done, std::size_t total) {
    if (elapsed.seconds() < 1.0) return;
    const int quarter = int(4 * done / std::max<std::size_t>(total, 1));
    if (stage == reported_stage && quarter == reported_quarter) return;
    if (stage != reported_stage) reported_quarter = -1;
    reported_stage = stage;
    if (quarter == reported_quarter) return;
    reported_quarter = quarter;
    std::fprintf(stderr, "refine: %s %zu/%zu (%.1f s)\n", stage, done, total, elapsed.seconds());
  };
  Result<align::Registration> r =
      align::refineRotations(frames, camera, prior, time_offset_s, imu_faults, options);
  if (!r) throw AlignmentRefused("cannot refine the rotations from the frames: " + r.reason());
  return std::move(r).value();
}

nlohmann::json reportJson(const align::Registration& r) {
  const align::RegistrationReport& p = r.report;
  nlohmann::json unlinked = nlohmann::json::array(), spans = nlohmann::json::array();
  for (const align::UnlinkedFrame& u : p.unlinked)
    unlinked.push_back({{"frame", u.frame}, {"reason", align::toString(u.reason)}});
  for (const align::InconsistentSpan& s : p.inconsistent_spans)
    spans.push_back({{"t_start_s", s.t_start},
                     {"t_end_s", s.t_end},
                     {"first_frame", s.first_frame},
                     {"frames", s.frames}});
  nlohmann::json j = {
      {"frames", p.frames},
      {"frames_outside_prior", p.frames_outside_prior},
      {"frames_linked", p.frames_linked},
      {"pairs_tried", p.pairs_tried},
      {"pairs_verified", p.pairs_verified},
      {"pairs_rotation_inconsistent", p.pairs_inconsistent},
      {"pairs_contradicting_prior", p.pairs_contradicting_prior},
      {"inliers_used", p.matches_used},
      {"mean_features_per_frame", p.mean_features},
      {"residual_rms_px",
       {{"before", p.residual_rms_px_before}, {"after", p.residual_rms_px_after}}},
      {"correction_deg", {{"mean", p.mean_correction_deg}, {"max", p.max_correction_deg}}},
      {"solver", {{"iterations", p.solver_iterations}, {"converged", p.solver_converged}}},
      {"frames_without_gyro_prior", p.frames_in_gyro_faults},
      {"frames_left_on_prior", unlinked},
      {"rotation_inconsistent_spans", spans},
      {"stages_s",
       {{"pairs", p.stages.pairs_s},
        {"detect", p.stages.detect_s},
        {"match", p.stages.match_s},
        {"verify", p.stages.verify_s},
        {"solve", p.stages.solve_s}}}};
  if (p.lens) {
    const align::LensEstimate& e = *p.lens;
    j["lens"] = {{"model", align::toString(e.family)},
                 {"image_width", e.width},
                 {"image_height", e.height},
                 {"focal_px", e.focal_px},
                 {"focal_sigma_px", e.focal_sigma_px},
                 {"k1", e.k1},
                 {"k1_sigma", e.k1_sigma},
                 {"focal_k1_correlation", e.focal_k1_correlation},
                 {"cx", e.cx},
                 {"cy", e.cy},
                 {"coarse_focal_px", e.coarse_focal_px},
                 {"optical_axis_turn_deg", e.turn_deg},
                 {"rounds", e.rounds},
                 {"frames", e.frames},
                 {"t_start_s", e.t_start},
                 {"t_end_s", e.t_end},
                 {"coarse_focal_s", p.stages.calibrate_s}};
  }
  return j;
}

namespace {

nlohmann::json agreementJson(const std::optional<align::FrameAgreement>& a) {
  if (!a) return nullptr;
  return {{"psnr_db", a->psnr_db},
          {"mean_abs_diff", a->mean_abs_diff},
          {"pairs", a->pairs},
          {"mean_overlap", a->mean_overlap}};
}

}  // namespace

align::FrameAgreementStream seamStream(const std::vector<double>& frame_ts,
                                       const render::CameraModel& camera, const RotationLog& prior,
                                       const align::Registration& r, double time_offset_s) {
  return align::FrameAgreementStream(camera,
                                     {render::matchFrames(frame_ts, prior, time_offset_s),
                                      render::matchFrames(frame_ts, r.rotations, time_offset_s)});
}

SeamCheck seamsOf(const align::FrameAgreementStream& stream) {
  return {stream.result(0), stream.result(1)};
}

SeamCheck checkSeams(const std::string& cam, const std::vector<double>& frame_ts,
                     const render::CameraModel& camera, const RotationLog& prior,
                     const align::Registration& r, double time_offset_s) {
  align::FrameAgreementStream stream = seamStream(frame_ts, camera, prior, r, time_offset_s);
  const std::unique_ptr<media::FrameReader> reader = media::openFrames(cam);
  const std::size_t declared = reader->declaredCount();
  ProgressLine progress("seams");
  const std::size_t batch_frames = media::streamBatchFrames(reader->width(), reader->height());
  for (FrameStack batch = reader->next(batch_frames); batch.count() > 0;
       batch = reader->next(batch_frames)) {
    stream.add(batch);
    progress(stream.framesSeen(), declared);
  }
  return seamsOf(stream);
}

void writeReport(const std::string& path, const align::Registration& r, double time_offset_s,
                 const SeamCheck& seams, const nlohmann::json& exposure) {
  if (path.empty()) return;
  nlohmann::json j = reportJson(r);
  j["time_offset_s"] = time_offset_s;
  j["seams"] = {{"frame_gap", align::FrameAgreementOptions{}.gap},
                {"prior", agreementJson(seams.prior)},
                {"refined", agreementJson(seams.refined)}};
  if (!exposure.is_null()) j["exposure"] = exposure;
  io::writeTextAtomically(path, j.dump(2) + "\n");
}

void printSeams(std::FILE* out, const SeamCheck& seams) {
  const auto figure = [](const std::optional<align::FrameAgreement>& a) {
    char buf[80];
    if (!a) return std::string("no overlapping pairs");
    std::snprintf(buf, sizeof buf, "%.1f dB (mean |dY| %.1f)", a->psnr_db, a->mean_abs_diff);
    return std::string(buf);
  };
  std::fprintf(out, "seams: frames %zu apart, warped into each other: prior %s, refined %s",
               align::FrameAgreementOptions{}.gap, figure(seams.prior).c_str(),
               figure(seams.refined).c_str());
  if (seams.refined)
    std::fprintf(out, " over %zu pairs (%.0f %% overlap)", seams.refined->pairs,
                 100.0 * seams.refined->mean_overlap);
  std::fprintf(out, "\n");
}

void printRegistration(std::FILE* out, const align::Registration& r) {
  const align::RegistrationReport& p = r.report;
  std::fprintf(out, "refine: %s\n", p.summary().c_str());
  printLens(out, p);
  if (!p.unlinked.empty()) {
    std::fprintf(out, "refine: %zu frames left on the prior:", p.unlinked.size());
    const std::size_t shown = std::min<std::size_t>(p.unlinked.size(), 8);
    for (std::size_t k = 0; k < shown; ++k)
      std::fprintf(out, "%s frame %zu (%s)", k ? "," : "", p.unlinked[k].frame,
                   align::toString(p.unlinked[k].reason));
    std::fprintf(out, "%s\n", shown < p.unlinked.size() ? ", ..." : "");
  }
  for (const align::InconsistentSpan& s : p.inconsistent_spans)
    std::fprintf(out,
                 "refine: frames %zu-%zu (%.2f-%.2f s) fit no rotation: the camera moved "
                 "(parallax) or the scene did\n",
                 s.first_frame, s.first_frame + s.frames - 1, s.t_start, s.t_end);
}

}  // namespace ukfpano::app
