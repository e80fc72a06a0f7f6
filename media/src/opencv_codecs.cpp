#include "opencv_codecs.hpp"

#include <dlfcn.h>

#include <filesystem>
#include <stdexcept>

namespace ukfpano::media::detail {
namespace {

namespace fs = std::filesystem;

constexpr const char* kModuleFile = "libukfpano_opencv_codecs.so";

/// The file of the program or shared object this code is linked into.
fs::path codecsCallerBinary() {
  Dl_info info{};
  if (::dladdr(reinterpret_cast<void*>(&openCvCodecs), &info) && info.dli_fname &&
      fs::path(info.dli_fname).is_absolute())
    return info.dli_fname;
  std::error_code ec;
  return fs::read_symlink("/proc/self/exe", ec);  // the main program: dladdr names it ""
}

/// Where the module may be, in order: beside the binary (the Python package), the installed
/// layout relative to it (bin/ -> lib/ukfpano/, wherever the prefix was moved), the build
/// tree, the configured install prefix (programs of other projects linking the library).
std::vector<fs::path> codecsModuleCandidates() {
  const fs::path dir = codecsCallerBinary().parent_path();
  return {dir / kModuleFile, dir / ".." / UKFPANO_INSTALL_LIBDIR / "ukfpano" / kModuleFile,
          fs::path(UKFPANO_CODECS_BUILD_PATH),
          fs::path(UKFPANO_INSTALL_FULL_LIBDIR) / "ukfpano" / kModuleFile};
}

const OpenCvCodecs* loadCodecsModule() {
  std::string tried, last_error;
  for (const fs::path& p : codecsModuleCandidates()) {
    std::error_code ec;
    if (!fs::exists(p, ec)) {
      tried += (tried.empty() ? "" : ", ") + p.lexically_normal().string();
      continue;
    }
    // Never closed: OpenCV's objects and its static state live to the end of the process.
    void* handle = ::dlopen(p.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      last_error = ::dlerror();
      tried += (tried.empty() ? "" : ", ") + p.lexically_normal().string();
      continue;
    }
    using Entry = const OpenCvCodecs* (*)();
    if (auto entry = reinterpret_cast<Entry>(::dlsym(handle, kOpenCvCodecsEntry))) return entry();
    last_error = p.string() + " has no " + kOpenCvCodecsEntry;
  }
  throw std::runtime_error("cannot load OpenCV's image and video codecs: " +
                           (last_error.empty()
                                ? "no " + std::string(kModuleFile) + " (looked at " + tried + ")"
                                : last_error));
}

}  // namespace

const OpenCvCodecs& openCvCodecs() {
  static const OpenCvCodecs* table = loadCodecsModule();
  return *table;
}

}  // namespace ukfpano::media::detail
