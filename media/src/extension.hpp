#pragma once
/// The file-name extension that picks a format, shared by the image reader and writers.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <string>

namespace ukfpano::media::detail {

/// The extension of p with its dot, lower case (".JPG" and ".jpg" name the same format).
inline std::string lowerExtension(const std::filesystem::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e;
}

}  // namespace ukfpano::media::detail
