#pragma once
/// Shared pieces of the renderer tests: a validated Vulkan context, scenes, image comparison.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <random>

#include "test_support.hpp"
#include "ukfpano/render/composite.hpp"
#include "ukfpano/render/vulkan_context.hpp"
#include "ukfpano/render/vulkan_error.hpp"
#include "ukfpano/sim/procedural_world.hpp"
#include "ukfpano/sim/synth.hpp"

namespace ukfpano::test {

/// One validated context per test program; nullptr when no Vulkan device exists here.
inline render::VulkanContext* gpuContext() {
  static std::unique_ptr<render::VulkanContext> ctx = [] {
    try {
      return std::make_unique<render::VulkanContext>(render::ContextOptions{{}, true});
    } catch (const std::exception& e) {
      std::fprintf(stderr, "no validated Vulkan context: %s\n", e.what());
      return std::unique_ptr<render::VulkanContext>();
    }
  }();
  return ctx.get();
}

/// GPU tests skip without a Vulkan device on a developer machine and fail under CI (which
/// installs lavapipe).
#define UKFPANO_REQUIRE_GPU()                                             \
  do {                                                                    \
    if (!::ukfpano::test::gpuContext()) {                                 \
      if (::ukfpano::test::inCi()) FAIL() << "no Vulkan device under CI"; \
      GTEST_SKIP() << "no Vulkan device (install mesa-vulkan-drivers)";   \
    }                                                                     \
  } while (false)

/// Validation messages already reported (or taken) by a test.
inline std::size_t& validationMessagesSeen() {
  static std::size_t seen = 0;
  return seen;
}

/// Messages since the last call to either function, marked seen. For the few tests that
/// provoke a message on purpose.
inline std::vector<std::string> takeValidationMessages() {
  if (!gpuContext()) return {};
  const auto messages = gpuContext()->validationMessages();
  std::vector<std::string> fresh(messages.begin() + std::ptrdiff_t(validationMessagesSeen()),
                                 messages.end());
  validationMessagesSeen() = messages.size();
  return fresh;
}

/// Any validation message fails the test that caused it.
inline void expectNoValidationMessages() {
  for (const std::string& m : takeValidationMessages()) ADD_FAILURE() << "validation: " << m;
}

inline glm::mat3 rotationFromYawPitchRoll(float yaw, float pitch, float roll) {
  const Mat3 R = (Eigen::AngleAxisd(yaw, Vec3::UnitZ()) * Eigen::AngleAxisd(pitch, Vec3::UnitY()) *
                  Eigen::AngleAxisd(roll, Vec3::UnitX()))
                     .toRotationMatrix();
  glm::mat3 m;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) m[c][r] = float(R(r, c));
  return m;
}

/// Orientations that exercise the hard cases: the +-180 deg seam, both poles, rolls, plus
/// random ones (fixed seed).
inline std::vector<glm::mat3> hardOrientations(int random_count, unsigned seed = 7) {
  constexpr float d = 3.14159265f / 180.0f;
  std::vector<glm::mat3> R = {rotationFromYawPitchRoll(0, 0, 0),
                              rotationFromYawPitchRoll(180 * d, 0, 0),
                              rotationFromYawPitchRoll(-170 * d, 10 * d, 30 * d),
                              rotationFromYawPitchRoll(40 * d, -89 * d, 0),
                              rotationFromYawPitchRoll(-60 * d, 80 * d, 20 * d),
                              rotationFromYawPitchRoll(100 * d, 90 * d, 0),
                              rotationFromYawPitchRoll(175 * d, -45 * d, -90 * d)};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> yaw(-180 * d, 180 * d), pitch(-85 * d, 85 * d),
      roll(-40 * d, 40 * d);
  for (int i = 0; i < random_count; ++i) {
    const float r = roll(rng), p = pitch(rng), y = yaw(rng);  // last first: see test::draw3
    R.push_back(rotationFromYawPitchRoll(y, p, r));
  }
  return R;
}

/// Frames of the procedural world seen from the given orientations (CPU synth).
inline FrameStack framesOf(const render::CameraModel& cam, const Rgba8Image& world,
                           const std::vector<glm::mat3>& R) {
  sim::SynthJob s;
  s.camera = cam;
  s.world = &world;
  s.R_world_cam = R;
  for (std::size_t i = 0; i < R.size(); ++i) s.ts.push_back(double(i));
  s.supersample = 1;
  return sim::synthesizeCpu(s);
}

/// Every frame of `frames`, in order, with its rotation.
inline render::CompositeJob jobOf(const render::PanoramaSpec& pano, const render::CameraModel& cam,
                                  render::Blend blend, const FrameStack& frames,
                                  const std::vector<glm::mat3>& R) {
  render::CompositeJob job;
  job.pano = pano;
  job.camera = cam;
  job.blend = blend;
  job.frames = &frames;
  job.R_world_cam = R;
  for (std::uint32_t k = 0; k < R.size(); ++k) job.frame_index.push_back(k);
  return job;
}

struct ImageAgreement {
  std::size_t covered = 0;     ///< pixels covered in either image
  std::size_t within_one = 0;  ///< covered in both, every channel within 1 level
  int max_diff = 0;
  double fraction() const { return covered ? double(within_one) / double(covered) : 1.0; }
};

inline ImageAgreement compareImages(const Rgba8Image& a, const Rgba8Image& b) {
  ImageAgreement r;
  for (std::size_t i = 0; i < a.pixels.size(); i += 4) {
    const bool ca = a.pixels[i + 3] != 0, cb = b.pixels[i + 3] != 0;
    if (!ca && !cb) continue;
    ++r.covered;
    if (ca != cb) continue;
    int m = 0;
    for (int c = 0; c < 3; ++c)
      m = std::max(m, std::abs(int(a.pixels[i + c]) - int(b.pixels[i + c])));
    r.max_diff = std::max(r.max_diff, m);
    if (m <= 1) ++r.within_one;
  }
  return r;
}

/// PSNR of a against b (8-bit levels) over the pixels both cover (alpha non-zero in both).
inline double psnrCovered(const Rgba8Image& a, const Rgba8Image& b) {
  double se = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.pixels.size(); i += 4) {
    if (!a.pixels[i + 3] || !b.pixels[i + 3]) continue;
    for (int c = 0; c < 3; ++c) {
      const double d = double(a.pixels[i + c]) - double(b.pixels[i + c]);
      se += d * d;
    }
    n += 3;
  }
  return 10.0 * std::log10(255.0 * 255.0 / (se / double(n)));
}

/// PSNR of `pano` against `reference` (the same size) over the pixels both cover, after one
/// least-squares gain per channel on `pano`: the overall exposure is a gauge, like the heading.
inline double psnrGainFitted(const Rgba8Image& pano, const Rgba8Image& reference) {
  double pr[3] = {}, pp[3] = {};
  for (std::size_t i = 0; i < pano.pixels.size(); i += 4) {
    if (!pano.pixels[i + 3] || !reference.pixels[i + 3]) continue;
    for (int c = 0; c < 3; ++c) {
      pr[c] += double(pano.pixels[i + c]) * reference.pixels[i + c];
      pp[c] += double(pano.pixels[i + c]) * pano.pixels[i + c];
    }
  }
  double se = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < pano.pixels.size(); i += 4) {
    if (!pano.pixels[i + 3] || !reference.pixels[i + 3]) continue;
    for (int c = 0; c < 3; ++c) {
      const double d = pr[c] / pp[c] * pano.pixels[i + c] - reference.pixels[i + c];
      se += d * d;
    }
    n += 3;
  }
  return 10.0 * std::log10(255.0 * 255.0 / (se / double(n)));
}

}  // namespace ukfpano::test
