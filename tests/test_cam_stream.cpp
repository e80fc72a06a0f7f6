// io::CameraFileStream against the whole-file reader (io::loadCameraFile, matio).
#include <cstring>
#include <fstream>
#include <random>

#include "mat_writer.hpp"
#include "test_support.hpp"
#include "ukfpano/io/cam_file.hpp"
#include "ukfpano/io/errors.hpp"

namespace ukfpano {
namespace {
namespace fs = std::filesystem;

class CamStream : public test::TempDirTest {
 protected:
  fs::path file(const std::string& name) const { return dir_ / name; }
};

/// H x W x 3 x K uint8 noise (fixed seed) in MATLAB's column-major order, and K times.
struct CamData {
  std::size_t h, w, k;
  std::vector<std::uint8_t> cam;
  std::vector<double> ts;
};

CamData noiseFrames(std::size_t h, std::size_t w, std::size_t k, unsigned seed) {
  CamData d{h, w, k, std::vector<std::uint8_t>(h * w * 3 * k), {}};
  std::mt19937 rng(seed);
  for (auto& b : d.cam) b = std::uint8_t(rng());
  for (std::size_t i = 0; i < k; ++i) d.ts.push_back(1000.25 + 0.1 * double(i));
  return d;
}

/// Every frame of the stream, in batches of `batch`.
FrameStack drain(const fs::path& p, std::size_t batch) {
  io::CameraFileStream s(p);
  FrameStack all;
  all.width = s.width();
  all.height = s.height();
  for (FrameStack b = s.next(batch); b.count() > 0; b = s.next(batch)) {
    EXPECT_LE(b.count(), batch);
    all.ts.insert(all.ts.end(), b.ts.begin(), b.ts.end());
    all.rgba.insert(all.rgba.end(), b.rgba.begin(), b.rgba.end());
  }
  EXPECT_EQ(s.next(batch).count(), 0u) << "stays at the end";
  return all;
}

void expectSameFrames(const FrameStack& a, const FrameStack& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.ts, b.ts);
  EXPECT_TRUE(a.rgba == b.rgba) << "pixels differ";
}

// Odd sizes (not multiples of the 32-pixel transpose blocks), both storage kinds and both
// variable orders, every batch size from one frame to more than the file holds.
TEST_F(CamStream, EqualsTheWholeFileReader) {
  const CamData d = noiseFrames(37, 45, 7, 5);
  for (matio_compression c : {MAT_COMPRESSION_ZLIB, MAT_COMPRESSION_NONE}) {
    for (bool ts_first : {false, true}) {
      const test::MatVariable cam{
          "cam", MAT_C_UINT8, MAT_T_UINT8, {d.h, d.w, 3, d.k}, d.cam.data()};
      const test::MatVariable ts{"ts", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, d.k}, d.ts.data()};
      const fs::path p = file("cam.mat");
      test::writeMat(p, ts_first ? std::vector{ts, cam} : std::vector{cam, ts}, c);
      const FrameStack whole = io::loadCameraFile(p);
      ASSERT_EQ(whole.count(), d.k);
      for (std::size_t batch : {1, 3, 7, 100}) {
        SCOPED_TRACE("compressed " + std::to_string(c == MAT_COMPRESSION_ZLIB) + ", ts first " +
                     std::to_string(ts_first) + ", batch " + std::to_string(batch));
        expectSameFrames(drain(p, batch), whole);
      }
    }
  }
}

// MATLAB drops the trailing singleton: one frame is H x W x 3.
TEST_F(CamStream, OneFrameFile) {
  const CamData d = noiseFrames(8, 12, 1, 6);
  test::writeMat(file("one.mat"), {{"cam", MAT_C_UINT8, MAT_T_UINT8, {d.h, d.w, 3}, d.cam.data()},
                                   {"ts", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, 1}, d.ts.data()}});
  expectSameFrames(drain(file("one.mat"), 4), io::loadCameraFile(file("one.mat")));
}

// Frames stored as another type than uint8 (matio converts them): read whole, the same frames.
TEST_F(CamStream, OtherStorageTypesFallBackToTheWholeReader) {
  const CamData d = noiseFrames(6, 10, 3, 7);
  std::vector<double> as_double(d.cam.begin(), d.cam.end());
  test::writeMat(file("double.mat"),
                 {{"cam", MAT_C_UINT8, MAT_T_DOUBLE, {d.h, d.w, 3, d.k}, as_double.data()},
                  {"ts", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, d.k}, d.ts.data()}});
  expectSameFrames(drain(file("double.mat"), 2), io::loadCameraFile(file("double.mat")));
}

// zlib data damaged past what opening inflates: the frames before the damage arrive, then one
// InputError names the file and the frame.
TEST_F(CamStream, CorruptCompressedDataEndsTheStreamNamingTheFrame) {
  constexpr std::size_t kFrames = 8;
  const CamData d = noiseFrames(240, 320, kFrames, 8);  // noise: compressed ~ stored size
  const fs::path p = file("corrupt.mat");
  test::writeMat(p, {{"cam", MAT_C_UINT8, MAT_T_UINT8, {d.h, d.w, 3, d.k}, d.cam.data()},
                     {"ts", MAT_C_DOUBLE, MAT_T_DOUBLE, {1, d.k}, d.ts.data()}});
  std::string bytes;
  {
    std::ifstream in(p, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  std::uint32_t element_bytes = 0;  // `cam` is the first element: tag at byte 128
  std::memcpy(&element_bytes, bytes.data() + 132, 4);
  std::fill_n(bytes.begin() + 136 + element_bytes * 3 / 4, 4096, '\0');
  std::ofstream(p, std::ios::binary) << bytes;

  io::CameraFileStream s(p);
  std::size_t delivered = 0;
  try {
    for (FrameStack b = s.next(1); b.count() > 0; b = s.next(1)) delivered += b.count();
    ADD_FAILURE() << "corrupt data accepted";
  } catch (const io::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(p.string()), std::string::npos) << what;
    EXPECT_NE(what.find("corrupt compressed data in frame " + std::to_string(delivered)),
              std::string::npos)
        << what;
  }
  // Damage at three quarters of the data: the first half of the frames are intact.
  EXPECT_GE(delivered, kFrames / 2);
  EXPECT_LT(delivered, kFrames);
}

}  // namespace
}  // namespace ukfpano
