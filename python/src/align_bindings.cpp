// Frames against rotations: the camera clock offset (align::estimateTimeOffset, the CLI's
// `align`) and image registration (align::refineRotations, the CLI's `refine`).
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <stdexcept>
#include <string>

#include "arrays.hpp"
#include "bindings.hpp"
#include "ukfpano/align/registration.hpp"
#include "ukfpano/align/time_offset.hpp"

namespace ukfpano::python {
namespace {

/// The estimate refused to guess (the CLI exits 3 with the same message).
class AlignmentRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Frames (K, H, W, 3 or 4) uint8 with their stamps (K,) as a FrameStack of the camera's size.
FrameStack frameStack(nb::handle frames, nb::handle ts, const render::CameraModel& camera) {
  const InArray<std::uint8_t> f = cameraFrames(frames, camera);
  const InArray<double> t = asArray<double>(ts, "ts", {-1}, "K");
  requireRows("ts", t.shape(0), "frames", f.shape(0));
  FrameStack stack;
  copyFrames(f, stack);
  stack.ts.assign(t.data(), t.data() + f.shape(0));
  return stack;
}

nb::dict timeOffset(nb::handle frames, nb::handle ts, nb::handle t, nb::handle q, nb::handle valid,
                    const render::CameraModel& camera, double search_s) {
  if (!(search_s >= 0.1 && search_s <= 10.0))
    throw nb::value_error("search_s: must be in [0.1, 10]");
  const FrameStack stack = frameStack(frames, ts, camera);
  const RotationLog log = rotationLog(t, q, valid, "t", "q_world_body", "valid");
  Result<align::TimeOffset> r = Failure{""};
  {
    nb::gil_scoped_release unlocked;
    r = align::estimateTimeOffset(stack, camera, log, {.search_s = search_s});
  }
  if (!r) throw AlignmentRefused("cannot estimate the camera time offset: " + r.reason());
  nb::dict d;
  d["offset_s"] = r->offset_s;
  d["uncertainty_s"] = r->uncertainty_s;
  d["confidence"] = r->confidence;
  d["pairs"] = r->pairs;
  d["evaluations"] = r->evaluations;
  return d;
}

nb::tuple refine(nb::handle frames, nb::handle ts, nb::handle t, nb::handle q, nb::handle valid,
                 const render::CameraModel& camera, double time_offset_s) {
  const FrameStack stack = frameStack(frames, ts, camera);
  const RotationLog prior = rotationLog(t, q, valid, "t", "q_world_body", "valid");
  Result<align::Registration> r = Failure{""};
  {
    nb::gil_scoped_release unlocked;
    r = align::refineRotations(stack, camera, prior, time_offset_s);
  }
  if (!r) throw AlignmentRefused("cannot refine the rotations from the frames: " + r.reason());
  const align::RegistrationReport& p = r->report;
  nb::dict report;
  report["summary"] = p.summary();
  report["frames"] = p.frames;
  report["frames_outside_prior"] = p.frames_outside_prior;
  report["frames_linked"] = p.frames_linked;
  report["pairs_tried"] = p.pairs_tried;
  report["pairs_verified"] = p.pairs_verified;
  report["residual_rms_px_before"] = p.residual_rms_px_before;
  report["residual_rms_px_after"] = p.residual_rms_px_after;
  report["mean_correction_deg"] = p.mean_correction_deg;
  report["max_correction_deg"] = p.max_correction_deg;
  RotationLog log = std::move(r).value().rotations;
  const std::size_t n = log.size();
  const nb::ndarray<nb::numpy, double> q_out = quatArray(log.q_world_body);
  return nb::make_tuple(ownedArray<double, double>(std::move(log.t), {n}), q_out, report);
}

}  // namespace

void bindAlign(nb::module_& m) {
  nb::exception<AlignmentRefused>(m, "AlignmentRefused", PyExc_RuntimeError);
  m.def("_align", &timeOffset, nb::arg("frames"), nb::arg("ts"), nb::arg("t"),
        nb::arg("q_world_body"), nb::arg("valid").none(), nb::arg("camera"), nb::arg("search_s"));
  m.def("_refine", &refine, nb::arg("frames"), nb::arg("ts"), nb::arg("t"), nb::arg("q_world_body"),
        nb::arg("valid").none(), nb::arg("camera"), nb::arg("time_offset_s"));
}

}  // namespace ukfpano::python
