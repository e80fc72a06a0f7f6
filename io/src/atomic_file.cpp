#include "ukfpano/io/atomic_file.hpp"

#include <unistd.h>

#include <fstream>
#include <system_error>

#include "ukfpano/io/errors.hpp"

namespace ukfpano::io {

void writeAtomically(const std::filesystem::path& path,
                     const std::function<void(const std::filesystem::path& tmp)>& write) {
  std::filesystem::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid());
  try {
    write(tmp);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw InputError(path.string(), "cannot write: " + ec.message());
  }
}

void writeTextAtomically(const std::filesystem::path& path, const std::string& content) {
  writeAtomically(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw InputError(path.string(), "cannot open for writing");
    out << content;
    out.close();
    if (!out) throw InputError(path.string(), "write failed");
  });
}

}  // namespace ukfpano::io
