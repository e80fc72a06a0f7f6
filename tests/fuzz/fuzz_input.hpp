#pragma once
/// libFuzzer input as a file: the loaders take paths (matio, OpenCV and the CSV reader all
/// open files themselves). One file per process, rewritten for every input.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "ukfpano/io/errors.hpp"

namespace ukfpano::fuzz {

inline std::filesystem::path writeInput(const std::uint8_t* data, std::size_t size,
                                        const char* extension) {
  static const std::filesystem::path path =
      std::filesystem::temp_directory_path() /
      ("ukfpano-fuzz-" + std::to_string(getpid()) + extension);
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), std::streamsize(size));
  return path;
}

/// Runs `load`, tolerating only an io::InputError: any other exception, a crash or a
/// sanitizer report escapes to libFuzzer as a finding.
template <class Load>
void loadOrInputError(Load&& load) {
  try {
    load();
  } catch (const io::InputError&) {
  }
}

}  // namespace ukfpano::fuzz
