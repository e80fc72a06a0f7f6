#include "ukfpano/io/cam_file.hpp"

#include <algorithm>
#include <cmath>

#include "cam_layout.hpp"
#include "mat_file.hpp"
#include "ukfpano/io/atomic_file.hpp"
#include "ukfpano/io/errors.hpp"

namespace ukfpano::io {

CamShape checkCamShape(const matvar_t* cam, const std::filesystem::path& path,
                       std::size_t ts_count) {
  if (cam->class_type != MAT_C_UINT8)
    throw InputError(path.string(), "'cam' must be uint8 RGB frames, found class " +
                                        std::to_string(cam->class_type));
  // MATLAB drops a trailing singleton dimension: one frame is H x W x 3.
  const bool ok_rank = cam->rank == 4 || cam->rank == 3;
  if (!ok_rank || cam->dims[2] != 3)
    throw InputError(path.string(),
                     "'cam' must be H x W x 3 x K (RGB frames), found " + shapeOf(cam));
  const CamShape shape{
      .height = cam->dims[0], .width = cam->dims[1], .frames = cam->rank == 4 ? cam->dims[3] : 1};
  if (shape.height == 0 || shape.width == 0 || shape.height > 16384 || shape.width > 16384)
    throw InputError(path.string(), "'cam' frame size " + std::to_string(shape.width) + " x " +
                                        std::to_string(shape.height) + " is out of range");
  if (shape.frames != ts_count)
    throw InputError(path.string(), "'cam' has " + std::to_string(shape.frames) +
                                        " frames but 'ts' has " + std::to_string(ts_count));
  return shape;
}

void planarToRgba(const std::uint8_t* stored, const CamShape& shape, std::uint8_t* rgba) {
  const std::size_t h = shape.height, w = shape.width;
  // cam(row, col, ch) sits at row + h * (col + w * ch). Transposed in 32 x 32 blocks so that
  // both the column-major reads and the row-major writes stay in cache.
  constexpr std::size_t kBlock = 32;
  const std::uint8_t* planes[3] = {stored, stored + h * w, stored + 2 * h * w};
  for (std::size_t c0 = 0; c0 < w; c0 += kBlock)
    for (std::size_t r0 = 0; r0 < h; r0 += kBlock)
      for (std::size_t col = c0; col < std::min(w, c0 + kBlock); ++col)
        for (std::size_t row = r0; row < std::min(h, r0 + kBlock); ++row) {
          std::uint8_t* p = rgba + (row * w + col) * 4;
          const std::size_t i = row + h * col;
          p[0] = planes[0][i];
          p[1] = planes[1][i];
          p[2] = planes[2][i];
          p[3] = 255;
        }
}

FrameStack loadCameraFile(const std::filesystem::path& path) {
  MatFile file = openMat(path);
  MatVar cam = readVariable(file.get(), path, "cam");
  FrameStack out;
  out.ts = readTimestamps(file.get(), path);
  const CamShape shape = checkCamShape(cam.get(), path, out.ts.size());
  out.width = int(shape.width);
  out.height = int(shape.height);
  out.rgba.resize(shape.frames * out.frameBytes());
  const auto* src = static_cast<const std::uint8_t*>(cam->data);
  for (std::size_t f = 0; f < shape.frames; ++f)
    planarToRgba(src + f * shape.storedFrameBytes(), shape, out.frame(f));
  return out;
}

void writeCameraFile(const std::filesystem::path& path, const FrameStack& frames) {
  const std::size_t h = std::size_t(frames.height), w = std::size_t(frames.width);
  const std::size_t k = frames.ts.size();
  std::vector<std::uint8_t> data(h * w * 3 * k);
  for (std::size_t f = 0; f < k; ++f)
    for (std::size_t ch = 0; ch < 3; ++ch)
      for (std::size_t col = 0; col < w; ++col)
        for (std::size_t row = 0; row < h; ++row)
          data[row + h * (col + w * (ch + 3 * f))] =
              frames.rgba[((f * h + row) * w + col) * 4 + ch];
  writeAtomically(path, [&](const std::filesystem::path& tmp) {
    MatFile file(Mat_CreateVer(tmp.string().c_str(), nullptr, MAT_FT_MAT5));
    if (!file) throw InputError(path.string(), "cannot create file");
    std::size_t cam_dims[4] = {h, w, 3, k};
    MatVar cam(Mat_VarCreate("cam", MAT_C_UINT8, MAT_T_UINT8, 4, cam_dims, data.data(),
                             MAT_F_DONT_COPY_DATA));
    std::size_t ts_dims[2] = {1, k};
    MatVar ts(Mat_VarCreate("ts", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, ts_dims,
                            const_cast<double*>(frames.ts.data()), MAT_F_DONT_COPY_DATA));
    if (!cam || !ts || Mat_VarWrite(file.get(), cam.get(), MAT_COMPRESSION_ZLIB) != 0 ||
        Mat_VarWrite(file.get(), ts.get(), MAT_COMPRESSION_ZLIB) != 0)
      throw InputError(path.string(), "cannot write camera frames (disk full?)");
  });
}

}  // namespace ukfpano::io
