#pragma once
/// Running the ukfpano binary from tests.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

#include "test_support.hpp"

namespace ukfpano {
namespace fs = std::filesystem;

struct CliRun {
  int exit_code;
  std::string output;  // stdout + stderr
};

inline CliRun runCli(const std::string& args) {
  // Appended, not a chain of operator+: GCC 12 warns falsely (-Warray-bounds) on the chain
  // once <string> comes from the precompiled header.
  std::string cmd = UKFPANO_CLI;
  cmd.append(" ").append(args).append(" 2>&1");
  FILE* pipe = ::popen(cmd.c_str(), "r");
  CliRun r{-1, ""};
  if (!pipe) return r;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), pipe)) r.output += buf.data();
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class Cli : public test::TempDirTest {
 protected:
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  /// No temporary file left behind by an aborted atomic write.
  void expectNoTemporaries() const {
    for (const auto& e : fs::directory_iterator(dir_))
      EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << "left behind: " << e.path();
  }
};

}  // namespace ukfpano
