#pragma once
/// `ukfpano bench pipeline`: the whole job against its rendering, side by side in one run. The
/// in-process figure renders frames already in memory (loaded, matched and prefiltered
/// beforehand, untimed; after one warm-up render) into the panorama, without writing it; the
/// whole-process figure is `ukfpano render` on the same input (read, prefilter, render,
/// encode, write), with its peak resident memory. Both run as children of this small process
/// (a child inherits its parent's peak RSS across exec, so the parent must not hold frames)
/// and alternate, so drift of a shared machine reaches both alike; the ratio is taken pair by
/// pair. Figures, never tests.
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace ukfpano::bench {

struct PipelineBenchOptions {
  std::string program;  ///< the ukfpano executable to run as the child
  std::string cam;      ///< camera frames for the default 320 x 240 pinhole (any input)
  std::string vicon;    ///< Vicon rotations (viconRotN.mat), as `render --vicon`
  double time_offset_s = 0.0;
  int width = 4096;  ///< height = width / 2, feather blend, PNG
  int repeats = 3;   ///< alternating pairs after one warm-up of each
  std::string out;   ///< the child's panorama (removed afterwards)
  std::optional<int> device;
};

/// The in-process side alone, in this process: {frames, frames_rendered, device, render_s}.
nlohmann::json renderInProcess(const PipelineBenchOptions& options);

/// The report: the workload, device, render_s and whole_s (median, min, max), the ratio
/// whole / render per pair (median, min, max) and the child's peak RSS; `row` is called after
/// each pair with {render_s, whole_s, peak_rss_mb}.
nlohmann::json pipelineBenchmark(const PipelineBenchOptions& options,
                                 const std::function<void(const nlohmann::json& row)>& row = {});

}  // namespace ukfpano::bench
