include(UkfpanoOpenCV)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMAGE_CODECS REQUIRED IMPORTED_TARGET libpng libtiff-4 libjpeg)

add_library(ukfpano_media
  src/image_file.cpp
  src/image_header.cpp
  src/strip_writer.cpp
  src/panorama_file.cpp
  src/video_file.cpp
)
add_library(ukfpano::media ALIAS ukfpano_media)
target_compile_features(ukfpano_media PUBLIC cxx_std_20)
target_include_directories(ukfpano_media PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(ukfpano_media PUBLIC ukfpano::core ukfpano::render ukfpano::io PRIVATE ukfpano::opencv PkgConfig::IMAGE_CODECS)
ukfpano_warnings(ukfpano_media)
