find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(ZLIB REQUIRED)

ukfpano_library(io
  src/errors.cpp
  src/atomic_file.cpp
  src/mat_file.cpp
  src/mat_loader.cpp
  src/cam_file.cpp
  src/cam_stream.cpp
  src/csv.cpp
  src/json_io.cpp
  src/mp4_boxes.cpp
  src/mp4_video.cpp
  src/gpmf_klv.cpp
  src/gopro_imu.cpp
  src/gopro_axes.cpp
  src/gcsv.cpp
  src/euroc_csv.cpp
  src/imu_any.cpp
  src/prepared_imu.cpp
)
target_link_libraries(ukfpano_io PUBLIC ukfpano::core ukfpano::filter nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::MATIO ZLIB::ZLIB)
# Its reader class holds an anonymous-namespace type, which a unity batch would flag
# (-Wsubobject-linkage).
set_source_files_properties(src/cam_stream.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
