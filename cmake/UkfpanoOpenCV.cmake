# OpenCV, as two targets:
#   ukfpano::opencv         core, imgproc, features2d: what the libraries link;
#   ukfpano::opencv_codecs  imgcodecs and videoio too: for media's codec module
#                           (media/codecs/) and the tests that write images and videos with
#                           OpenCV directly. The libraries reach these through the module only:
#                           linked, they bring ~240 shared libraries to every start.
include_guard(GLOBAL)
# From Debian's per-module -dev packages (libopencv-dev pulls ~200 packages; we need five:
# features2d for registration). Debian ships OpenCVConfig.cmake only in libopencv-dev, so when
# it is absent the modules are found one by one.
find_package(OpenCV QUIET COMPONENTS core imgproc features2d imgcodecs videoio)
add_library(ukfpano_opencv INTERFACE)
add_library(ukfpano_opencv_codecs INTERFACE)
if(OpenCV_FOUND)
  target_link_libraries(ukfpano_opencv INTERFACE opencv_features2d opencv_imgproc opencv_core)
  target_include_directories(ukfpano_opencv SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(ukfpano_opencv_codecs INTERFACE opencv_videoio opencv_imgcodecs
    ukfpano_opencv)
else()
  find_path(UKFPANO_OPENCV_INCLUDE opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
  target_include_directories(ukfpano_opencv SYSTEM INTERFACE ${UKFPANO_OPENCV_INCLUDE})
  foreach(module features2d flann imgproc core videoio imgcodecs)
    find_library(UKFPANO_OPENCV_${module} opencv_${module} REQUIRED)
  endforeach()
  foreach(module features2d flann imgproc core)
    target_link_libraries(ukfpano_opencv INTERFACE ${UKFPANO_OPENCV_${module}})
  endforeach()
  target_link_libraries(ukfpano_opencv_codecs INTERFACE ${UKFPANO_OPENCV_videoio}
    ${UKFPANO_OPENCV_imgcodecs} ukfpano_opencv)
endif()
add_library(ukfpano::opencv ALIAS ukfpano_opencv)
add_library(ukfpano::opencv_codecs ALIAS ukfpano_opencv_codecs)
