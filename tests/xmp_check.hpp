#pragma once
/// Reads the XMP packet out of a JPEG (APP1 "http://ns.adobe.com/xap/1.0/") and checks that it
/// is well-formed XML: every element closed in order, every attribute value quoted.
#include <fstream>
#include <iterator>
#include <optional>
#include <string>
#include <vector>

namespace ukfpano::test {

inline std::optional<std::string> jpegXmp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string d((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto byte = [&](std::size_t i) { return static_cast<unsigned char>(d[i]); };
  if (d.size() < 4 || byte(0) != 0xFF || byte(1) != 0xD8) return std::nullopt;
  static const std::string kNs("http://ns.adobe.com/xap/1.0/\0", 29);
  for (std::size_t i = 2; i + 4 <= d.size();) {  // walk the marker segments up to SOS
    if (byte(i) != 0xFF) return std::nullopt;
    const unsigned marker = byte(i + 1);
    if (marker == 0xDA) break;
    const std::size_t len = (std::size_t(byte(i + 2)) << 8) | byte(i + 3);
    if (marker == 0xE1 && d.compare(i + 4, kNs.size(), kNs) == 0)
      return d.substr(i + 4 + kNs.size(), len - 2 - kNs.size());
    i += 2 + len;
  }
  return std::nullopt;
}

/// "" if well-formed, else what is wrong.
inline std::string xmlProblem(const std::string& x) {
  std::vector<std::string> open;
  for (std::size_t i = x.find('<'); i != std::string::npos; i = x.find('<', i)) {
    const std::size_t end = x.find('>', i);
    if (end == std::string::npos) return "unterminated tag";
    const std::string tag = x.substr(i + 1, end - i - 1);
    i = end + 1;
    if (tag.empty() || tag[0] == '?' || tag[0] == '!') continue;
    if (tag[0] == '/') {
      if (open.empty() || open.back() != tag.substr(1))
        return "mismatched </" + tag.substr(1) + ">";
      open.pop_back();
      continue;
    }
    std::size_t quotes = 0;
    for (char c : tag) quotes += c == '"';
    if (quotes % 2) return "unbalanced quotes in <" + tag + ">";
    if (tag.back() != '/') open.push_back(tag.substr(0, tag.find_first_of(" \n\t")));
  }
  return open.empty() ? "" : "unclosed <" + open.back() + ">";
}

}  // namespace ukfpano::test
