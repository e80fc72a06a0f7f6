#include "rpy_plot.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "ukfpano/filter/evaluation.hpp"
#include "ukfpano/media/image_file.hpp"

namespace ukfpano::app {
namespace {

constexpr int kWidth = 1400;
constexpr int kPanelHeight = 260;
constexpr int kLeft = 80, kRight = 30, kTop = 50, kGap = 40, kBottom = 50;
const cv::Scalar kColours[] = {{40, 40, 40}, {40, 120, 230}, {200, 100, 20}, {60, 170, 60}};

double niceStep(double range, int target_ticks) {
  const double raw = range / target_ticks;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (raw <= m * mag) return m * mag;
  return 10.0 * mag;
}

std::string label(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, std::abs(v - std::round(v)) < 1e-9 ? "%.0f" : "%.1f", v);
  return buf;
}

}  // namespace

double headingRad(const std::optional<Metrics>& m) {
  return m ? m->heading_offset_deg * std::numbers::pi / 180.0 : 0.0;
}

void writeRpyPlot(const std::filesystem::path& path, const std::string& title,
                  const std::vector<PlotSeries>& series, double t0) {
  constexpr double kDeg = 180.0 / std::numbers::pi;
  const int height = kTop + 3 * kPanelHeight + 2 * kGap + kBottom;
  cv::Mat img(height, kWidth, CV_8UC3, cv::Scalar(255, 255, 255));
  double t_min = 1e300, t_max = -1e300;
  std::vector<std::vector<cv::Vec4d>> rpy(series.size());  // t, roll, pitch, yaw (deg)
  for (std::size_t s = 0; s < series.size(); ++s) {
    const RotationLog& r = *series[s].rotations;
    for (std::size_t i = 0; i < r.size(); ++i) {
      if (!r.valid[i]) continue;
      const Vec3 a = rollPitchYaw(rotateHeading(r.q_world_body[i], series[s].heading_rad)) * kDeg;
      const double t = r.t[i] + series[s].time_shift_s - t0;
      rpy[s].push_back({t, a[0], a[1], a[2]});
      t_min = std::min(t_min, t);
      t_max = std::max(t_max, t);
    }
  }
  if (t_max <= t_min) t_max = t_min + 1.0;
  const char* names[] = {"roll (deg)", "pitch (deg)", "yaw (deg)"};
  cv::putText(img, title, {kLeft, 32}, cv::FONT_HERSHEY_SIMPLEX, 0.8, {0, 0, 0}, 2, cv::LINE_AA);
  const int plot_w = kWidth - kLeft - kRight;
  for (int panel = 0; panel < 3; ++panel) {
    const int y0 = kTop + panel * (kPanelHeight + kGap);
    double lo = 1e300, hi = -1e300;
    for (const auto& ser : rpy)
      for (const auto& p : ser) {
        lo = std::min(lo, p[panel + 1]);
        hi = std::max(hi, p[panel + 1]);
      }
    if (hi <= lo) {
      lo -= 1;
      hi += 1;
    }
    const double step = niceStep(hi - lo, 5);
    lo = std::floor(lo / step) * step;
    hi = std::ceil(hi / step) * step;
    auto X = [&](double t) {
      return kLeft + static_cast<int>((t - t_min) / (t_max - t_min) * plot_w);
    };
    auto Y = [&](double v) {
      return y0 + kPanelHeight - static_cast<int>((v - lo) / (hi - lo) * kPanelHeight);
    };
    for (double v = lo; v <= hi + 1e-9; v += step) {
      cv::line(img, {kLeft, Y(v)}, {kLeft + plot_w, Y(v)}, {225, 225, 225}, 1);
      cv::putText(img, label(v), {8, Y(v) + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {60, 60, 60}, 1,
                  cv::LINE_AA);
    }
    const double tstep = niceStep(t_max - t_min, 10);
    for (double t = std::ceil(t_min / tstep) * tstep; t <= t_max + 1e-9; t += tstep) {
      cv::line(img, {X(t), y0}, {X(t), y0 + kPanelHeight}, {235, 235, 235}, 1);
      if (panel == 2)
        cv::putText(img, label(t), {X(t) - 10, y0 + kPanelHeight + 20}, cv::FONT_HERSHEY_SIMPLEX,
                    0.45, {60, 60, 60}, 1, cv::LINE_AA);
    }
    cv::rectangle(img, {kLeft, y0}, {kLeft + plot_w, y0 + kPanelHeight}, {120, 120, 120}, 1);
    cv::putText(img, names[panel], {kLeft + 6, y0 + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.55, {0, 0, 0},
                1, cv::LINE_AA);
    for (std::size_t s = 0; s < rpy.size(); ++s) {
      std::vector<cv::Point> pts;
      double prev = 0;
      auto flush = [&] {
        if (pts.size() > 1)
          cv::polylines(img, pts, false, kColours[s % 4], s == 0 ? 2 : 1, cv::LINE_AA);
        pts.clear();
      };
      for (const auto& p : rpy[s]) {
        // Break the line at +-180 deg wraps instead of drawing a vertical stroke.
        if (!pts.empty() && std::abs(p[panel + 1] - prev) > 180.0) flush();
        pts.emplace_back(X(p[0]), Y(p[panel + 1]));
        prev = p[panel + 1];
      }
      flush();
    }
  }
  // Legend, top right.
  int lx = kWidth - kRight - 170 * static_cast<int>(series.size());
  for (std::size_t s = 0; s < series.size(); ++s, lx += 170) {
    cv::line(img, {lx, 26}, {lx + 30, 26}, kColours[s % 4], 3, cv::LINE_AA);
    cv::putText(img, series[s].label, {lx + 36, 31}, cv::FONT_HERSHEY_SIMPLEX, 0.55, {0, 0, 0}, 1,
                cv::LINE_AA);
  }
  cv::putText(img, "time (s)", {kLeft + plot_w / 2 - 30, height - 10}, cv::FONT_HERSHEY_SIMPLEX,
              0.5, {0, 0, 0}, 1, cv::LINE_AA);

  Rgba8Image rgba(img.cols, img.rows);
  cv::cvtColor(img, cv::Mat(rgba.height, rgba.width, CV_8UC4, rgba.pixels.data()),
               cv::COLOR_BGR2RGBA);
  media::writeImage(path, rgba);
}

}  // namespace ukfpano::app
