#include "ukfpano/media/gains_file.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "ukfpano/io/atomic_file.hpp"
#include "ukfpano/io/errors.hpp"

namespace ukfpano::media {

std::vector<glm::vec3> readGainsFile(const std::filesystem::path& path,
                                     std::size_t expected_frames) {
  const std::string file = path.string();
  std::ifstream in(path);
  if (!in) throw io::InputError(file, "cannot be read");
  std::vector<glm::vec3> gains;
  int columns = 0;
  std::string line;
  for (std::size_t number = 1; std::getline(in, line); ++number) {
    const std::size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream words(line);
    std::vector<double> values;
    std::string word;
    while (words >> word) {
      std::size_t used = 0;
      double v = 0;
      try {
        v = std::stod(word, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != word.size())
        throw io::InputError(file,
                             "line " + std::to_string(number) + ": '" + word + "' is not a number");
      values.push_back(v);
    }
    if (values.size() != 1 && values.size() != 3)
      throw io::InputError(file, "line " + std::to_string(number) + " holds " +
                                     std::to_string(values.size()) +
                                     " numbers; a gain line holds 1 (grey) or 3 (r g b)");
    if (columns == 0) columns = int(values.size());
    if (int(values.size()) != columns)
      throw io::InputError(file, "line " + std::to_string(number) + " holds " +
                                     std::to_string(values.size()) + " numbers, the first " +
                                     std::to_string(columns));
    for (double v : values)
      if (!(v > 0) || !std::isfinite(v))
        throw io::InputError(file, "line " + std::to_string(number) + ": gain " +
                                       std::to_string(v) + " is not a finite positive number");
    gains.push_back(columns == 1 ? glm::vec3(float(values[0]))
                                 : glm::vec3(float(values[0]), float(values[1]), float(values[2])));
  }
  if (in.bad()) throw io::InputError(file, "read error");
  if (expected_frames > 0 && gains.size() != expected_frames)
    throw io::InputError(file, "holds " + std::to_string(gains.size()) + " gains for " +
                                   std::to_string(expected_frames) + " frames");
  return gains;
}

void writeGainsFile(const std::filesystem::path& path, const std::vector<glm::vec3>& gains) {
  bool grey = true;
  for (const glm::vec3& g : gains) grey = grey && g.r == g.g && g.g == g.b;
  std::string text;
  char buf[96];
  for (const glm::vec3& g : gains) {
    if (grey)
      std::snprintf(buf, sizeof buf, "%.9g\n", double(g.r));
    else
      std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g\n", double(g.r), double(g.g), double(g.b));
    text += buf;
  }
  io::writeTextAtomically(path, text);
}

}  // namespace ukfpano::media
