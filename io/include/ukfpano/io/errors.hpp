#pragma once
#include <stdexcept>
#include <string>

namespace ukfpano::io {

/// A problem with an input or output file: carries the path and what is wrong with it, so the
/// CLI prints one line "PATH: PROBLEM" and exits with kExitInputError.
class InputError : public std::runtime_error {
 public:
  InputError(std::string path, const std::string& problem);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace ukfpano::io
