// Shared part of the libFuzzer targets (fuzz/README.md): each target writes the input to a file
// private to the process and runs one of tandem's readers on it, through the same entry point the
// program uses. The contract every reader keeps, checked here on every input:
//   - a clean result, or an io::ParamError / io::DataError (anything else escaping is a finding);
//   - the error message names the file (an error that names neither file nor place is a finding);
//   - no crash, no sanitizer report, no allocation beyond libFuzzer's -rss_limit_mb.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "tandem/io/errors.hpp"

namespace tandem::fuzz {

/// A file of this process (in $TMPDIR or /tmp) holding the input; its name carries `ext`.
inline const std::string& input_file(const char* ext) {
  static const std::string path = [&] {
    const char* tmp = std::getenv("TMPDIR");
    return std::string(tmp && *tmp ? tmp : "/tmp") + "/tandem_fuzz_" + std::to_string(::getpid()) + "_input" + ext;
  }();
  return path;
}

inline void write_input(const std::string& path, const std::uint8_t* data, std::size_t size) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
}

[[noreturn]] inline void finding(const char* what, const std::string& msg) {
  std::fprintf(stderr, "tandem fuzz finding: %s: %s\n", what, msg.c_str());
  std::abort();
}

/// Runs `fn`; a ParamError/DataError must name `name` (the file or the origin given to the reader),
/// any other exception is a finding.
template <typename F>
void expect_clean_or_named_error(const std::string& name, F&& fn) {
  try {
    fn();
  } catch (const io::ParamError& e) {
    if (std::string(e.what()).find(name) == std::string::npos) finding("ParamError without the file name", e.what());
  } catch (const io::DataError& e) {
    if (std::string(e.what()).find(name) == std::string::npos) finding("DataError without the file name", e.what());
  } catch (const std::exception& e) {
    finding("unexpected exception type", e.what());
  } catch (...) {
    finding("unexpected non-std exception", "");
  }
}

}  // namespace tandem::fuzz
