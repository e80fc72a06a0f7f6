#pragma once
#include <CLI/CLI.hpp>
#include <functional>

namespace ukfpano::app {

/// Each subcommand registers its options on `app` and returns the action to run if chosen.
using Action = std::function<int()>;
Action addEstimateCommand(CLI::App& app);
Action addCalibrateCommand(CLI::App& app);
Action addTuneCommand(CLI::App& app);
Action addBenchCommand(CLI::App& app);
Action addDemoCommand(CLI::App& app);
Action addRenderCommand(CLI::App& app);
Action addSynthCommand(CLI::App& app);
Action addDevicesCommand(CLI::App& app);
Action addAlignCommand(CLI::App& app);
Action addRefineCommand(CLI::App& app);
Action addRunCommand(CLI::App& app);
Action addEvaluateCommand(CLI::App& app);
Action addExportImuCommand(CLI::App& app);

}  // namespace ukfpano::app
