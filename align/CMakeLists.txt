# ukfpano::align: registration of the camera against the IMU (clock offset; image registration).
find_package(Ceres 2.1 REQUIRED)
include(UkfpanoOpenCV)
ukfpano_library(align
  src/time_offset.cpp
  src/frame_pairs.cpp
  src/features.cpp
  src/rotation_ransac.cpp
  src/rotation_solve.cpp
  src/ray_residuals.cpp
  src/lens.cpp
  src/coarse_focal.cpp
  src/calibration_frames.cpp
  src/pair_links.cpp
  src/registration.cpp
  src/registration_report.cpp
  src/frame_agreement.cpp
  src/frame_digest.cpp
  src/image_rotations.cpp
  src/imu_to_camera.cpp
  src/photometric_estimate.cpp
  src/photometric_residuals.cpp
)
target_link_libraries(ukfpano_align PUBLIC ukfpano::filter ukfpano::render
  PRIVATE Ceres::ceres ukfpano::opencv)
