// The IMU and rotation CSV loaders on arbitrary bytes: return or io::InputError, nothing else.
#include "fuzz_input.hpp"
#include "ukfpano/io/csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = ukfpano::fuzz::writeInput(data, size, ".csv");
  ukfpano::fuzz::loadOrInputError([&] { ukfpano::io::loadImuCsv(path); });
  ukfpano::fuzz::loadOrInputError([&] { ukfpano::io::loadRotationCsv(path); });
  return 0;
}
