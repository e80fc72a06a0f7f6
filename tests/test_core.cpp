// ukfpano::core: Result/Status, parallelFor, Stopwatch.
#include <gtest/gtest.h>

#include <atomic>
#include <string>
#include <vector>

#include "ukfpano/core.hpp"

namespace ukfpano {
namespace {

Result<double> safeInverse(double x) {
  if (x == 0.0) return Failure{"zero has no inverse"};
  return 1.0 / x;
}

TEST(Result, CarriesTheValueOrTheReason) {
  const Result<double> ok = safeInverse(4.0);
  ASSERT_TRUE(ok.ok());
  EXPECT_TRUE(static_cast<bool>(ok));
  EXPECT_EQ(*ok, 0.25);
  EXPECT_EQ(ok.value(), 0.25);
  const Result<double> failed = safeInverse(0.0);
  ASSERT_FALSE(failed.ok());
  EXPECT_FALSE(static_cast<bool>(failed));
  EXPECT_EQ(failed.reason(), "zero has no inverse");
}

TEST(Result, MovesItsValueOut) {
  Result<std::vector<int>> r = std::vector<int>{1, 2, 3};
  const std::vector<int> v = std::move(r).value();
  EXPECT_EQ(v.size(), 3u);
}

TEST(Status, DefaultIsSuccessAndFailureKeepsItsReason) {
  const Status ok;
  EXPECT_TRUE(ok.ok());
  const Status failed = Failure{"singular"};
  EXPECT_FALSE(failed.ok());
  EXPECT_EQ(failed.reason(), "singular");
}

TEST(ResultDeathTest, ReadingTheWrongAlternativeIsAContractViolation) {
  EXPECT_DEATH((void)safeInverse(0.0).value(), "contract violated: ok\\(\\)");
  EXPECT_DEATH((void)safeInverse(2.0).reason(), "contract violated: !ok\\(\\)");
}

TEST(ParallelFor, VisitsEveryIndexExactlyOnce) {
  for (unsigned threads : {1u, 3u, 0u}) {
    std::vector<std::atomic<int>> hits(1000);
    parallelFor(hits.size(), threads, [&](std::size_t i) { ++hits[i]; });
    for (const auto& h : hits) ASSERT_EQ(h.load(), 1) << threads << " threads";
  }
  parallelFor(0, 2, [](std::size_t) { FAIL() << "no index in an empty range"; });
}

TEST(Stopwatch, IsMonotonicAndRestarts) {
  Stopwatch w;
  const double a = w.seconds();
  const double b = w.seconds();
  EXPECT_GE(a, 0.0);
  EXPECT_GE(b, a);
  w.restart();
  EXPECT_GE(w.seconds(), 0.0);
}

TEST(Image, CoveredPixelsCountsNonZeroAlpha) {
  Rgba8Image img(3, 2);
  EXPECT_EQ(img.coveredPixels(), 0u);
  img.at(2, 1)[3] = 255;
  img.at(0, 0)[3] = 1;
  EXPECT_EQ(img.coveredPixels(), 2u);
  FrameStack frames;
  frames.width = 4;
  frames.height = 2;
  frames.ts = {0.0, 1.0};
  frames.rgba.resize(2 * frames.frameBytes());
  EXPECT_EQ(frames.frame(1) - frames.frame(0), std::ptrdiff_t(frames.frameBytes()));
}

}  // namespace
}  // namespace ukfpano
