#include <cstdio>

#include "ukfpano/align/registration.hpp"

namespace ukfpano::align {

std::optional<FeatureKind> parseFeatureKind(const std::string& s) {
  if (s == "orb") return FeatureKind::kOrb;
  if (s == "akaze") return FeatureKind::kAkaze;
  if (s == "sift") return FeatureKind::kSift;
  return std::nullopt;
}

const char* toString(FeatureKind f) {
  switch (f) {
    case FeatureKind::kOrb:
      return "orb";
    case FeatureKind::kAkaze:
      return "akaze";
    case FeatureKind::kSift:
      return "sift";
  }
  return "?";
}

std::optional<LensFamily> parseLensFamily(const std::string& s) {
  if (s == "fisheye") return LensFamily::kFisheye;
  if (s == "radtan") return LensFamily::kRadtan;
  return std::nullopt;
}

const char* toString(LensFamily f) {
  switch (f) {
    case LensFamily::kFisheye:
      return "fisheye";
    case LensFamily::kRadtan:
      return "radtan";
  }
  return "?";
}

const char* toString(UnlinkedReason r) {
  switch (r) {
    case UnlinkedReason::kNoOverlap:
      return "no overlapping frame by the prior";
    case UnlinkedReason::kNoFeatures:
      return "too few features (texture)";
    case UnlinkedReason::kNoVerifiedPair:
      return "no pair verified";
    case UnlinkedReason::kRotationInconsistent:
      return "matches fit no rotation";
  }
  return "?";
}

std::string RegistrationReport::summary() const {
  if (frames_linked == 0)
    return "no frame linked to another (" + std::to_string(pairs_tried) +
           " pairs tried): every rotation left on the prior";
  char line[320];
  std::snprintf(line, sizeof line,
                "%zu of %zu frames linked, %zu of %zu pairs verified (%zu fit no rotation, %zu "
                "contradict the prior, %zu rejected by the solve), %zu matches, residual RMS "
                "%.2f -> %.2f px, corrections mean %.3f max %.3f deg",
                frames_linked, frames, pairs_verified, pairs_tried, pairs_inconsistent,
                pairs_contradicting_prior, pairs_rejected_by_solve, matches_used,
                residual_rms_px_before, residual_rms_px_after, mean_correction_deg,
                max_correction_deg);
  return line;
}

bool inInconsistentSpan(const RegistrationReport& report, std::size_t frame) {
  for (const InconsistentSpan& s : report.inconsistent_spans)
    if (frame >= s.first_frame && frame < s.first_frame + s.frames) return true;
  return false;
}

FrameStack withoutInconsistentSpans(const FrameStack& frames, const RegistrationReport& report) {
  FrameStack out;
  out.width = frames.width;
  out.height = frames.height;
  for (std::size_t k = 0; k < frames.count(); ++k) {
    if (inInconsistentSpan(report, k)) continue;
    out.ts.push_back(frames.ts[k]);
    out.rgba.insert(out.rgba.end(), frames.frame(k), frames.frame(k) + frames.frameBytes());
  }
  return out;
}

}  // namespace ukfpano::align
