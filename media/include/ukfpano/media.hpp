#pragma once
/// ukfpano::media (OpenCV, libpng/libtiff/libjpeg): image, video and lens files, panorama files
/// written whole or in bands.
#include "ukfpano/media/gains_file.hpp"
#include "ukfpano/media/image_file.hpp"
#include "ukfpano/media/lens_file.hpp"
#include "ukfpano/media/panorama_file.hpp"
#include "ukfpano/media/strip_writer.hpp"
#include "ukfpano/media/video_file.hpp"
