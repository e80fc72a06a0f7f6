// The three .mat loaders on arbitrary bytes: each either returns or throws io::InputError;
// anything else (a crash, a sanitizer report, another exception) is a finding.
#include "fuzz_input.hpp"
#include "ukfpano/io/cam_file.hpp"
#include "ukfpano/io/mat_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = ukfpano::fuzz::writeInput(data, size, ".mat");
  ukfpano::fuzz::loadOrInputError([&] { ukfpano::io::loadEse650Imu(path); });
  ukfpano::fuzz::loadOrInputError([&] { ukfpano::io::loadVicon(path); });
  ukfpano::fuzz::loadOrInputError([&] { ukfpano::io::loadCameraFile(path); });
  return 0;
}
