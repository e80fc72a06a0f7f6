// The IMU and rotation CSV loaders on arbitrary bytes: return or io::InputError, nothing else.
#include "fuzz_input.hpp"
#include "ukfpano/io/csv.hpp"
#include "ukfpano/io/errors.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = ukfpano::fuzz::writeInput(data, size, ".csv");
  try {
    ukfpano::io::loadImuCsv(path);
  } catch (const ukfpano::io::InputError&) {
  }
  try {
    ukfpano::io::loadRotationCsv(path);
  } catch (const ukfpano::io::InputError&) {
  }
  return 0;
}
