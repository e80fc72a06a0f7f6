# tunedFilterParams(): data/filter_params.json compiled in, so the filter needs no JSON parser.
set(tuned_json ${PROJECT_SOURCE_DIR}/data/filter_params.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${tuned_json})
file(READ ${tuned_json} tuned)
foreach(key bias_state gyro_noise bias_walk accel_noise magnitude_tolerance nis_gate min_accel_g
    fault_rate_noise initial_attitude_sigma initial_bias_sigma)
  string(JSON value GET "${tuned}" ${key})
  if(key STREQUAL "bias_state")
    if(value)
      set(value true)
    else()
      set(value false)
    endif()
  endif()
  set(UKFPANO_TUNED_${key} ${value})
endforeach()
configure_file(src/tuned_params.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/tuned_params.cpp @ONLY)

add_library(ukfpano_filter
  src/quaternion.cpp
  src/static_interval.cpp
  src/faults.cpp
  src/calibration.cpp
  src/estimator.cpp
  src/orientation_filter.cpp
  src/evaluation.cpp
  src/interpolation.cpp
  src/tuning.cpp
  src/simulator.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/tuned_params.cpp
)
add_library(ukfpano::filter ALIAS ukfpano_filter)
target_compile_features(ukfpano_filter PUBLIC cxx_std_20)
target_include_directories(ukfpano_filter PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(ukfpano_filter PUBLIC Eigen3::Eigen)
ukfpano_warnings(ukfpano_filter)
# errno from libm is never read here; without it sqrt inlines and sin/cos fuse (UKF hot path).
target_compile_options(ukfpano_filter PRIVATE -fno-math-errno)
