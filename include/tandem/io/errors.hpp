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

/// An option of a job (runtime::run_sim_job, eval::run_eval_job) is wrong: a value outside its
/// range, an unknown name, options that exclude each other, an output that is also an input. The
/// message names the option as the command line spells it ("--rate: ..."). The program's usage
/// error (exit 2, apps/tandem/command.hpp) is this class; in Python it is a ValueError.
class OptionError : public std::invalid_argument {
 public:
  explicit OptionError(const std::string& msg) : std::invalid_argument(msg) {}
};

}  // namespace tandem::io
