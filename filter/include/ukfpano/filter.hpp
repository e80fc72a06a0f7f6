#pragma once
/// ukfpano::filter (Eigen only): calibration, the quaternion UKF, the streaming OrientationFilter,
/// the OrientationSmoother of a whole recording, runFilter over a recording, evaluation against
/// ground truth, tuning.
#include "ukfpano/filter/calibration.hpp"
#include "ukfpano/filter/estimator.hpp"
#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/filter/faults.hpp"
#include "ukfpano/filter/filter_params.hpp"
#include "ukfpano/filter/imu_to_camera.hpp"
#include "ukfpano/filter/imu_types.hpp"
#include "ukfpano/filter/interpolation.hpp"
#include "ukfpano/filter/models.hpp"
#include "ukfpano/filter/orientation_filter.hpp"
#include "ukfpano/filter/prepare.hpp"
#include "ukfpano/filter/quantisation.hpp"
#include "ukfpano/filter/quaternion.hpp"
#include "ukfpano/filter/smoother.hpp"
#include "ukfpano/filter/tuning.hpp"
#include "ukfpano/filter/ukf.hpp"
