# The shipped parameters, compiled in from the files that hold them (data/).
include(UkfpanoEmbedJson)
set(UKFPANO_FILTER_GENERATED ${CMAKE_CURRENT_BINARY_DIR}/include)
ukfpano_embed_json(${PROJECT_SOURCE_DIR}/data/filter_params.json
  ${UKFPANO_FILTER_GENERATED}/ukfpano/filter/detail/shipped_filter_params.hpp
  ukfpano::detail::shipped_filter_params)
ukfpano_embed_json(${PROJECT_SOURCE_DIR}/data/calibration.json
  ${UKFPANO_FILTER_GENERATED}/ukfpano/filter/detail/shipped_calibration.hpp
  ukfpano::detail::shipped_calibration)

ukfpano_library(filter
  src/quaternion.cpp
  src/static_interval.cpp
  src/quantisation.cpp
  src/faults.cpp
  src/calibration.cpp
  src/prepare.cpp
  src/estimator.cpp
  src/orientation_filter.cpp
  src/smoother.cpp
  src/evaluation.cpp
  src/interpolation.cpp
  src/tuning.cpp
  src/imu_to_camera.cpp
)
target_include_directories(ukfpano_filter PUBLIC $<BUILD_INTERFACE:${UKFPANO_FILTER_GENERATED}>)
target_link_libraries(ukfpano_filter PUBLIC ukfpano::core Eigen3::Eigen)
# errno from libm is never read here; without it sqrt inlines and sin/cos fuse (UKF hot path).
target_compile_options(ukfpano_filter PRIVATE -fno-math-errno)
