#pragma once
/// `ukfpano bench render`: a fixed stitching workload timed on the GPU path and the CPU
/// reference (figures, not tests).
#include <CLI/CLI.hpp>
#include <optional>
#include <string>

namespace ukfpano::app {

struct BenchRenderArgs {
  bool json = false;
  int frames = 1000;
  int width = 4096;
  std::string blend = "feather";
  int repeats = 3;
  int cpu_repeats = 1;
  bool matrix = false;
  std::optional<int> device;
};

void addBenchRenderOptions(CLI::App& c, BenchRenderArgs& a);
int runBenchRender(const BenchRenderArgs& a);

}  // namespace ukfpano::app
