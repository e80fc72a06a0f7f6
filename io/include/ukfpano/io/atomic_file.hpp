#pragma once
#include <filesystem>
#include <functional>
#include <string>

namespace ukfpano::io {

/// Writes `path` all-or-nothing: `write` fills a temporary file beside it, which is renamed
/// over `path` only if `write` returns without throwing. A failed run leaves no partial file.
void writeAtomically(const std::filesystem::path& path,
                     const std::function<void(const std::filesystem::path& tmp)>& write);

/// writeAtomically for text content.
void writeTextAtomically(const std::filesystem::path& path, const std::string& content);

}  // namespace ukfpano::io
