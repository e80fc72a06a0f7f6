#include "ukfpano/media/frame_source.hpp"

#include <algorithm>
#include <cstring>

#include "frame_readers.hpp"
#include "ukfpano/core/ensure.hpp"
#include "ukfpano/io/cam_file.hpp"
#include "ukfpano/io/errors.hpp"

namespace ukfpano::media {
namespace {

/// A camera file read as its `cam` variable inflates (io::CameraFileStream).
class CameraFileReader final : public FrameReader {
 public:
  explicit CameraFileReader(const std::filesystem::path& path) : stream_(path) {}
  int width() const override { return stream_.width(); }
  int height() const override { return stream_.height(); }
  std::size_t declaredCount() const override { return stream_.timestamps().size(); }
  FrameStack next(std::size_t max_frames) override { return stream_.next(max_frames); }

 private:
  io::CameraFileStream stream_;
};

bool hasMatExtension(const std::filesystem::path& path) {
  std::string e = path.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  return e == ".mat";
}

}  // namespace

std::unique_ptr<FrameReader> openFrames(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw io::InputError(path.string(), "no such file");
  if (std::filesystem::is_directory(path, ec)) return openImageFolder(path);
  if (hasMatExtension(path)) return std::make_unique<CameraFileReader>(path);
  return openVideo(path);
}

FrameStack loadFrames(const std::filesystem::path& path, const FrameProgress& progress) {
  const std::unique_ptr<FrameReader> reader = openFrames(path);
  FrameStack all;
  all.width = reader->width();
  all.height = reader->height();
  for (FrameStack batch = reader->next(kFrameBatch); batch.count() > 0;
       batch = reader->next(kFrameBatch)) {
    if (all.count() == 0) {
      all.rgba.reserve(reader->declaredCount() * batch.frameBytes());
    } else if (batch.ts.front() <= all.ts.back()) {
      throw io::InputError(path.string(), "frame times do not increase");
    }
    all.ts.insert(all.ts.end(), batch.ts.begin(), batch.ts.end());
    all.rgba.insert(all.rgba.end(), batch.rgba.begin(), batch.rgba.end());
    if (progress) progress(all.count(), reader->declaredCount());
  }
  return all;
}

}  // namespace ukfpano::media
