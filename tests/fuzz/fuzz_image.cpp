// The image loader (PNG, JPEG, TIFF through OpenCV) on arbitrary bytes: return or
// io::InputError, nothing else. The extension does not matter: decoders sniff the content.
#include "fuzz_input.hpp"
#include "ukfpano/media/image_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = ukfpano::fuzz::writeInput(data, size, ".img");
  ukfpano::fuzz::loadOrInputError([&] { ukfpano::media::readImage(path); });
  return 0;
}
