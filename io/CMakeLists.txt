find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(ZLIB REQUIRED)

add_library(ukfpano_io
  src/errors.cpp
  src/atomic_file.cpp
  src/mat_file.cpp
  src/mat_loader.cpp
  src/cam_file.cpp
  src/csv.cpp
  src/json_io.cpp
)
add_library(ukfpano::io ALIAS ukfpano_io)
target_compile_features(ukfpano_io PUBLIC cxx_std_20)
target_include_directories(ukfpano_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(ukfpano_io PUBLIC ukfpano::core ukfpano::filter nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::MATIO ZLIB::ZLIB)
ukfpano_warnings(ukfpano_io)
