// Calibration and filter-parameter JSON on arbitrary bytes: return or io::InputError only.
#include "fuzz_input.hpp"
#include "ukfpano/io/json_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = ukfpano::fuzz::writeInput(data, size, ".json");
  ukfpano::fuzz::loadOrInputError([&] {
    const nlohmann::json j = ukfpano::io::readJsonFile(path);
    ukfpano::fuzz::loadOrInputError([&] { ukfpano::io::calibrationFromJson(j, path.string()); });
    ukfpano::io::filterParamsFromJson(j, path.string());
  });
  return 0;
}
