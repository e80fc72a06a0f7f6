#pragma once
/// ukfpano::align: registration of the camera against the IMU (the camera clock offset).
#include "ukfpano/align/imu_to_camera.hpp"
#include "ukfpano/align/photometric.hpp"
#include "ukfpano/align/time_offset.hpp"
