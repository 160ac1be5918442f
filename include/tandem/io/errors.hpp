#pragma once

#include <stdexcept>
#include <string>

namespace tandem::io {

/// A parameter file or data file could not be used. The message names the file, the place (field,
/// line, byte offset) and the problem.
class ParamError : public std::runtime_error {
 public:
  explicit ParamError(const std::string& msg) : std::runtime_error(msg) {}
};

class DataError : public std::runtime_error {
 public:
  explicit DataError(const std::string& msg) : std::runtime_error(msg) {}
};

}  // namespace tandem::io
