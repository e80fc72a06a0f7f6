#pragma once
/// Gains files: one exposure gain per frame, as text (docs/conventions.md#gains-file): one line
/// per frame in the recording's order, each 1 number (grey) or 3 (red, green, blue), every line
/// alike; blank lines and lines starting with '#' are skipped.
#include <cstddef>
#include <filesystem>
#include <glm/glm.hpp>
#include <vector>

namespace ukfpano::media {

/// Reads the gains (grey ones as three equal channels). Throws io::InputError naming the file
/// and line for a missing or unreadable file, a line with another count of numbers than the
/// first, a gain that is not a finite positive number, and (expected_frames > 0) a line count
/// other than expected_frames.
std::vector<glm::vec3> readGainsFile(const std::filesystem::path& path,
                                     std::size_t expected_frames = 0);

/// Writes the same format atomically: 1 column when every gain is grey, else 3.
void writeGainsFile(const std::filesystem::path& path, const std::vector<glm::vec3>& gains);

}  // namespace ukfpano::media
