// Files in and out, with the rules every reader and writer of tandem follows (docs/data_formats.md,
// "Files"): an input is a regular file no larger than its format's limit, read whole, and every
// problem is an error naming the file; an output never replaces an existing file or directory unless
// the caller asks (`--force` on the command line), is written under a temporary name beside its
// target and renamed into place when complete, and is never one of the run's own inputs.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "tandem/io/errors.hpp"

namespace tandem::io {

/// A closed or half-open interval of physically plausible values, with its unit for messages.
/// Every numeric field of a parameter file, a column map or a command-line option is checked
/// against one (docs/parameter_files.md, "Ranges").
struct Range {
  double lo = 0, hi = 0;
  bool lo_open = false;  ///< lo itself excluded: (lo, hi]
  std::string unit;      ///< e.g. "N m", "deg/s", "Hz" (may be empty for dimensionless values)

  static Range closed(double lo, double hi, std::string unit) { return {lo, hi, false, std::move(unit)}; }
  /// (0, hi]
  static Range positive(double hi, std::string unit) { return {0, hi, true, std::move(unit)}; }
  /// [0, hi]
  static Range non_negative(double hi, std::string unit) { return {0, hi, false, std::move(unit)}; }
  /// The same interval for a value stored in another unit: the bounds divided by `factor`
  /// (value_in_new_unit * factor = value_in_this_unit), e.g. a range in deg for a file in rad.
  Range in_unit(double factor, std::string new_unit) const;
  bool contains(double v) const;  ///< false for NaN and infinities
  /// "(0, 500] N m", "[-360, 360] deg".
  std::string text() const;
};

/// "expected a number in <range>, got <v>": the common wording of a range error.
std::string range_message(const Range& r, double v);

/// Formats a number for messages (up to 10 significant digits; nan, inf as such).
std::string format_number(double v);

/// Size limits of the readers (bytes).
inline constexpr std::size_t kMaxJsonBytes = std::size_t(16) << 20;     ///< parameter files, maps, manifests, run.json
inline constexpr std::size_t kMaxTextTableBytes = std::size_t(1) << 30; ///< CSV, .mot/.sto, events
inline constexpr std::size_t kMaxBinaryBytes = std::size_t(4) << 30;    ///< C3D, run logs

/// The whole content of a regular file. DataError "<path>: <problem>" when it does not exist, is a
/// directory or another non-regular file, cannot be read, or is larger than `max_bytes` (the message
/// names `what`, e.g. "a C3D file", and the limit).
std::string read_file(const std::string& path, std::size_t max_bytes, const std::string& what);

/// The absolute, normalised form of a path (symlinks of existing parts resolved).
std::string absolute_path(const std::string& path);

/// True when both paths name the same existing file or directory (symlinks and hard links resolved).
bool same_file(const std::string& a, const std::string& b);

/// One file a run used: what it was for, its absolute path and its FNV-1a 64 hash (file_hash()).
struct UsedFile {
  std::string role;  ///< "params", "supervisor", "trial", "map", "events", "grf", "template", ...
  std::string path;  ///< absolute
  std::string hash;  ///< 16 hex digits
};
/// Records an existing file (throws DataError when it cannot be read).
UsedFile used_file(const std::string& role, const std::string& path);
/// "<role> <absolute path> (hash <h>)" of used_file(role, path): a training input in a fitted file's
/// "source" field.
std::string provenance(const std::string& role, const std::string& path);

/// Whether an output may replace what exists at its path.
enum class Overwrite { kRefuse, kReplace };

/// Throws DataError "<output>: is also the <role> input (<input>)" when `output` names the same file
/// as any input (symlinks resolved). Inputs that do not exist are ignored.
void refuse_same_file(const std::string& output, const std::vector<std::pair<std::string, std::string>>& role_and_input);

/// Throws OptionError (errors.hpp) "<out_option> <out> and <option> <input> are the same file: an output
/// never replaces one of the run's inputs" when `out` names the same file as one of the inputs, given
/// with the option that named each (the command line's and the jobs' check). Inputs that do not exist
/// are ignored.
void refuse_output_is_input(const std::string& out_option, const std::string& out,
                            const std::vector<std::pair<std::string, std::string>>& option_and_input);

/// Checks an output path before the work that produces it: with kRefuse an existing path is a
/// DataError "<path>: exists (give --force to replace it)".
void check_output_free(const std::string& path, Overwrite ow);

/// Writes `text` to `path` through a uniquely named temporary file in the same folder, renamed into
/// place when complete (a failed write leaves nothing behind). With kRefuse an existing file is
/// never replaced (atomically: the rename itself refuses); a directory is never replaced.
void write_file_atomic(const std::string& path, const std::string& text, Overwrite ow);

/// An output directory built under a temporary name beside its target and renamed into place by
/// commit(): readers never see a half-written directory, a failure leaves nothing behind (the
/// destructor removes an uncommitted temporary directory). `marker` is the file that identifies a
/// directory of this kind ("run.json", "index.html"): with kReplace, commit() replaces an existing
/// directory only when it is empty or holds its marker (so --force never deletes an unrelated folder).
class StagedDirectory {
 public:
  StagedDirectory(std::string target, Overwrite ow, std::string marker);
  ~StagedDirectory();
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;

  /// The temporary directory to write into.
  const std::string& path() const { return tmp_; }
  const std::string& target() const { return target_; }
  /// Renames the temporary directory to the target (replacing the old one when allowed).
  void commit();

 private:
  std::string target_, tmp_, marker_;
  Overwrite ow_;
  bool committed_ = false;
};

}  // namespace tandem::io
