// ukfpano: orientation from raw IMU data with a quaternion UKF (see README.md).
#include <cstdio>
#include <exception>
#include <new>
#include <vector>

#include "alignment.hpp"
#include "commands.hpp"
#include "inputs.hpp"
#include "ukfpano/io/errors.hpp"
#include "ukfpano/render/vulkan_error.hpp"

int main(int argc, char** argv) {
  using namespace ukfpano::app;
  CLI::App app{
      "ukfpano: camera orientation from raw IMU data (quaternion UKF) and panoramas (Vulkan)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "ukfpano 0.1.0");
  std::vector<std::pair<CLI::App*, Action>> commands;
  auto add = [&](Action (*registrar)(CLI::App&)) {
    const std::size_t before = app.get_subcommands({}).size();
    Action a = registrar(app);
    commands.emplace_back(app.get_subcommands({})[before], std::move(a));
  };
  add(addEstimateCommand);
  add(addCalibrateCommand);
  add(addTuneCommand);
  add(addEvaluateCommand);
  add(addExportImuCommand);
  add(addBenchCommand);
  add(addRunCommand);
  add(addRenderCommand);
  add(addSynthCommand);
  add(addAlignCommand);
  add(addRefineCommand);
  add(addDevicesCommand);
  add(addDemoCommand);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }
  try {
    for (auto& [sub, action] : commands)
      if (sub->parsed()) return action();
  } catch (const CLI::ValidationError& e) {
    std::fprintf(stderr, "ukfpano: error: %s\n", e.what());
    return kExitUsage;
  } catch (const ukfpano::render::NoVulkanDevice& e) {
    std::fprintf(stderr, "ukfpano: error: %s\n", e.what());
    return kExitNoDevice;
  } catch (const AlignmentRefused& e) {
    std::fprintf(stderr, "ukfpano: error: %s\n", e.what());
    return kExitNumerical;
  } catch (const ukfpano::io::InputError& e) {
    std::fprintf(stderr, "ukfpano: error: %s\n", e.what());
    return kExitInputError;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr,
                 "ukfpano: error: out of memory (inputs or outputs too large for this "
                 "machine; large panoramas can be written in bands, see --band-rows)\n");
    return kExitNumerical;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ukfpano: error: %s\n", e.what());
    return kExitNumerical;
  }
  return kExitUsage;
}
