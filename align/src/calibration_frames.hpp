#pragma once
/// The frames lens self-calibration uses (docs/registration.md#lens-self-calibration): those
/// where the prior turns. A recording that mostly translates (a drone's forward flight) and
/// turns for a moment (a pan) constrains the focal length only through the turn; the frames
/// of the flight give pixel motion that no rotation explains (parallax) and prior turns that are
/// the gyro's unestimated bias, and both pull a rotation-only lens away from the truth.
#include <optional>
#include <vector>

#include "ukfpano/align/registration.hpp"

namespace ukfpano::align::detail {

/// The prior's turn rate at each frame (rad/s): the angle between its rotations
/// calibration_rate_window_s / 2 before and after the frame's capture time (the window clipped
/// to the log), over the window's length; 0 for a frame outside the prior. Frames stamped ts were
/// captured at ts - time_offset_s.
std::vector<double> priorTurnRates(const std::vector<double>& ts, const RotationLog& prior,
                                   double time_offset_s, const RegistrationOptions& o);

/// The indices (increasing) of the turn: the run of frames consecutive in capture time around
/// the fastest-turning one whose turn rates are at least calibration_min_rate_of_peak times
/// its. nullopt when that run is every frame with a prior (the motion is one turn: calibrate
/// on all of them), shorter than 3 frames, or turns the optical axis by less than
/// calibration_min_turn_deg (the rates' scatter, not a turn: the whole recording's refusal or
/// estimate then says what the motion gives). One run, not every frame that turns that fast: a
/// filter settling at the start of a recording turns its prior too (the shared GoPro
/// recording's UKF: 8 deg/s in its first 0.2 s, against the pan's 32).
std::optional<std::vector<std::size_t>> turningFrames(const std::vector<double>& ts,
                                                      const RotationLog& prior,
                                                      double time_offset_s,
                                                      const RegistrationOptions& o);

}  // namespace ukfpano::align::detail
