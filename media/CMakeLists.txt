include(UkfpanoOpenCV)
include(GNUInstallDirs)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMAGE_CODECS REQUIRED IMPORTED_TARGET libpng libtiff-4 libjpeg)

# OpenCV's imgcodecs and videoio, loaded by the library on first use (src/opencv_codecs.hpp):
# installed to lib/ukfpano/ beside the program's lib/, and into the Python package.
add_library(ukfpano_codecs_module MODULE codecs/opencv_codecs_module.cpp)
set_target_properties(ukfpano_codecs_module PROPERTIES OUTPUT_NAME ukfpano_opencv_codecs)
target_compile_features(ukfpano_codecs_module PRIVATE cxx_std_20)
target_link_libraries(ukfpano_codecs_module PRIVATE ukfpano::opencv_codecs)
ukfpano_warnings(ukfpano_codecs_module)
install(TARGETS ukfpano_codecs_module LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/ukfpano)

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
  src/opencv_codecs.cpp
)
target_link_libraries(ukfpano_media PUBLIC ukfpano::core ukfpano::render ukfpano::io
  PRIVATE ukfpano::opencv PkgConfig::IMAGE_CODECS ${CMAKE_DL_LIBS})
target_compile_definitions(ukfpano_media PRIVATE
  UKFPANO_CODECS_BUILD_PATH="$<TARGET_FILE:ukfpano_codecs_module>"
  UKFPANO_INSTALL_LIBDIR="${CMAKE_INSTALL_LIBDIR}"
  UKFPANO_INSTALL_FULL_LIBDIR="${CMAKE_INSTALL_FULL_LIBDIR}")
# Whatever links the library finds the module built.
add_dependencies(ukfpano_media ukfpano_codecs_module)
