include_guard(GLOBAL)
# OpenCV from Debian's per-module -dev packages (libopencv-dev pulls ~200 packages; we need
# five: features2d for registration). Debian ships OpenCVConfig.cmake only in libopencv-dev, so when it is absent
# the modules are found one by one and wrapped in one imported target.
find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs videoio features2d)
if(OpenCV_FOUND)
  add_library(ukfpano_opencv INTERFACE)
  target_link_libraries(ukfpano_opencv INTERFACE ${OpenCV_LIBS})
  target_include_directories(ukfpano_opencv SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
else()
  find_path(UKFPANO_OPENCV_INCLUDE opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
  add_library(ukfpano_opencv INTERFACE)
  target_include_directories(ukfpano_opencv SYSTEM INTERFACE ${UKFPANO_OPENCV_INCLUDE})
  foreach(module features2d flann videoio imgcodecs imgproc core)
    find_library(UKFPANO_OPENCV_${module} opencv_${module} REQUIRED)
    target_link_libraries(ukfpano_opencv INTERFACE ${UKFPANO_OPENCV_${module}})
  endforeach()
endif()
add_library(ukfpano::opencv ALIAS ukfpano_opencv)
