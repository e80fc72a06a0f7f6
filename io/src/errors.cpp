#include "ukfpano/io/errors.hpp"

namespace ukfpano::io {

InputError::InputError(std::string path, const std::string& problem)
    : std::runtime_error(path + ": " + problem), path_(std::move(path)) {}

}  // namespace ukfpano::io
