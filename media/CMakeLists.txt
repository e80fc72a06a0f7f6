include(UkfpanoOpenCV)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMAGE_CODECS REQUIRED IMPORTED_TARGET libpng libtiff-4 libjpeg)

ukfpano_library(media
  src/image_file.cpp
  src/image_header.cpp
  src/strip_writer.cpp
  src/panorama_file.cpp
  src/video_file.cpp
  src/video_reader.cpp
  src/image_folder_reader.cpp
  src/frame_source.cpp
  src/lens_file.cpp
  src/gains_file.cpp
)
target_link_libraries(ukfpano_media PUBLIC ukfpano::core ukfpano::render ukfpano::io
  PRIVATE ukfpano::opencv PkgConfig::IMAGE_CODECS)
