#pragma once
/// Image registration for the commands (refine, run, demo): progress on stderr, the report as
/// JSON and as lines.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "ukfpano/align/frame_agreement.hpp"
#include "ukfpano/align/frame_digest.hpp"
#include "ukfpano/align/registration.hpp"

namespace ukfpano::app {

/// align::refineRotations on the frames' digest (with the features of
/// featureSettings(options)) with "refine: ..." progress on stderr; throws AlignmentRefused with
/// the reason when it gives no result.
align::Registration refineWithProgress(const align::FrameDigest& frames,
                                       const render::CameraModel& camera, const RotationLog& prior,
                                       double time_offset_s,
                                       const std::vector<FaultInterval>& imu_faults,
                                       align::RegistrationOptions options = {});

/// The report file: counts, residuals, stage times, the frames left on the prior and why, the
/// rotation-inconsistent spans.
nlohmann::json reportJson(const align::Registration& r);

/// The seam check of the panorama: frames FrameAgreementOptions::gap apart warped into each
/// other with the prior's rotations and with the refined ones (docs/registration.md).
struct SeamCheck {
  std::optional<align::FrameAgreement> prior, refined;
};

/// The seam check's stream (both figures at once) for frames stamped `frame_ts` (the input's
/// order): fed by a streamed pass (run's render or video) or by checkSeams below.
align::FrameAgreementStream seamStream(const std::vector<double>& frame_ts,
                                       const render::CameraModel& camera, const RotationLog& prior,
                                       const align::Registration& r, double time_offset_s);
SeamCheck seamsOf(const align::FrameAgreementStream& stream);

/// The same as a streamed pass of its own over `cam` (media::openFrames), "seams: N %"
/// progress on stderr: two frames gap apart meet in a sliding window, so the figures are those
/// of the gathered frames.
SeamCheck checkSeams(const std::string& cam, const std::vector<double>& frame_ts,
                     const render::CameraModel& camera, const RotationLog& prior,
                     const align::Registration& r, double time_offset_s);

/// The report JSON with the time offset used and the seam check, written atomically to `path`
/// (nothing when empty): `refine --report` and `run --report`; `exposure`, unless null, as
/// the report's "exposure" (run's exposureJson).
void writeReport(const std::string& path, const align::Registration& r, double time_offset_s,
                 const SeamCheck& seams, const nlohmann::json& exposure = nullptr);

/// "seams: frames 10 apart, warped into each other: prior 21.3 dB, refined 27.9 dB (...)".
void printSeams(std::FILE* out, const SeamCheck& seams);

/// What registration did, for a command's summary: the report's one line, then the unlinked
/// frames and the rotation-inconsistent spans (parallax or moving objects), if any.
void printRegistration(std::FILE* out, const align::Registration& r);

}  // namespace ukfpano::app
