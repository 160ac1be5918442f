// Internal helpers of tandem::io for reading parameter files with messages that name the field:
//   "<file>: field <path>: expected <what>, got <value>".
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tandem/core/gait_estimators.hpp"
#include "tandem/io/errors.hpp"
#include "tandem/io/files.hpp"
#include "tandem/io/params.hpp"

namespace tandem::io::detail {

using nlohmann::json;

/// A cursor into a JSON document that knows its file name and dotted field path.
class Field {
 public:
  Field(const json& j, std::string file, std::string path) : j_(&j), file_(std::move(file)), path_(std::move(path)) {}

  const json& value() const { return *j_; }
  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }

  [[noreturn]] void fail(const std::string& expected) const {
    throw ParamError(file_ + ": field " + path_ + ": expected " + expected + ", got " + describe(*j_));
  }
  [[noreturn]] void fail_msg(const std::string& msg) const { throw ParamError(file_ + ": field " + path_ + ": " + msg); }

  bool has(const std::string& key) const { return j_->is_object() && j_->contains(key); }
  Field operator[](const std::string& key) const {
    if (!j_->is_object()) fail("an object");
    auto it = j_->find(key);
    if (it == j_->end()) throw ParamError(file_ + ": field " + join(key) + ": missing");
    return Field(*it, file_, join(key));
  }
  Field at(std::size_t i) const {
    if (!j_->is_array()) fail("an array");
    if (i >= j_->size()) fail("at least " + std::to_string(i + 1) + " elements");
    return Field((*j_)[i], file_, path_ + "[" + std::to_string(i) + "]");
  }
  std::size_t size() const {
    if (!j_->is_array()) fail("an array");
    return j_->size();
  }

  std::string str() const {
    if (!j_->is_string()) fail("a string");
    return j_->get<std::string>();
  }
  std::string str_or(const std::string& key, const std::string& def) const { return has(key) ? (*this)[key].str() : def; }

  double num() const {
    if (!j_->is_number()) fail("a number");
    const double v = j_->get<double>();
    if (!std::isfinite(v)) fail("a finite number");
    return v;
  }
  double num_or(const std::string& key, double def) const { return has(key) ? (*this)[key].num() : def; }
  double positive() const {
    const double v = num();
    if (!(v > 0)) fail("a number > 0");
    return v;
  }
  double non_negative() const {
    const double v = num();
    if (!(v >= 0)) fail("a number >= 0");
    return v;
  }
  /// A finite number inside a physical range (in the file's unit): "field X: expected a number in
  /// (0, 500] N m, got 1e+300". Every numeric field is read through this, its range next to the read.
  double num(const Range& r) const {
    const double v = num();
    if (!r.contains(v)) fail("a number in " + r.text());
    return v;
  }
  double num_or(const std::string& key, double def, const Range& r) const { return has(key) ? (*this)[key].num(r) : def; }
  /// An integer in [lo, hi].
  int integer(int lo, int hi) const {
    if (!j_->is_number_integer()) fail("an integer");
    const auto v = j_->get<std::int64_t>();
    if (v < lo || v > hi) fail("an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(v);
  }
  int integer() const {
    if (!j_->is_number_integer()) fail("an integer");
    const auto v = j_->get<std::int64_t>();
    if (v < INT32_MIN || v > INT32_MAX) fail("an integer that fits 32 bits");
    return static_cast<int>(v);
  }
  int int_or(const std::string& key, int def) const { return has(key) ? (*this)[key].integer() : def; }

  std::vector<double> vec(std::size_t n) const {
    if (!j_->is_array() || j_->size() != n) fail("an array of " + std::to_string(n) + " numbers");
    std::vector<double> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = at(i).num();
    return v;
  }
  /// n numbers, each inside `r`.
  std::vector<double> vec(std::size_t n, const Range& r) const {
    if (!j_->is_array() || j_->size() != n) fail("an array of " + std::to_string(n) + " numbers");
    std::vector<double> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = at(i).num(r);
    return v;
  }
  /// A rows x cols matrix (array of rows); with `r`, every entry inside it.
  Eigen::MatrixXd mat(Eigen::Index rows, Eigen::Index cols, const Range* entry_range = nullptr) const {
    const std::string shape = std::to_string(rows) + " x " + std::to_string(cols);
    if (!j_->is_array() || static_cast<Eigen::Index>(j_->size()) != rows) fail("a " + shape + " matrix (array of rows)");
    Eigen::MatrixXd m(rows, cols);
    const Range* range = entry_range;
    for (Eigen::Index r = 0; r < rows; ++r) {
      Field row = at(static_cast<std::size_t>(r));
      if (!row.value().is_array() || static_cast<Eigen::Index>(row.value().size()) != cols)
        row.fail("a row of " + std::to_string(cols) + " numbers (matrix " + shape + ")");
      for (Eigen::Index c = 0; c < cols; ++c) {
        const Field e = row.at(static_cast<std::size_t>(c));
        m(r, c) = range ? e.num(*range) : e.num();
      }
    }
    return m;
  }

 private:
  std::string join(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  /// A value for a message: scalars as written (strings cut at 80 characters), containers by their
  /// size only (never serialised: a message stays one short line whatever the input).
  static std::string describe(const json& v) {
    if (v.is_null()) return "null";
    if (v.is_object()) return "an object of " + std::to_string(v.size()) + " fields";
    if (v.is_array()) return "an array of " + std::to_string(v.size()) + " elements";
    std::string got = v.dump();
    if (got.size() > 80) got = got.substr(0, 77) + "...";
    return got;
  }
  const json* j_;
  std::string file_;
  std::string path_;
};

/// Limits of every JSON document tandem reads (parameter files, column maps, manifests, run.json).
inline constexpr int kMaxJsonDepth = 32;

/// Parses JSON text with the rules of every tandem JSON file: ParamError "<name>: ..." on a syntax
/// error (line and column), a number out of double range, a key given twice in one object ("field
/// supervisor.torque_limit_nm: duplicated key"), nesting deeper than kMaxJsonDepth, or more than
/// kMaxJsonBytes of text. Uses nlohmann-json's parser callback; the library does the parsing.
json parse_json_text(const std::string& text, const std::string& name);

/// Reads a whole file (regular file, at most kMaxJsonBytes) and parses it with parse_json_text().
json parse_json_file(const std::string& path);

/// A controller parameter file opened for its loader: parsed once, its header (ParamInfo: schema
/// version, method, name, hip_angle_def, hash) read and checked to name `method` (else a ParamError
/// "field method: expected ..."). The preamble every load_<method>() shares (src/io/params.cpp).
struct ParamFile {
  json root;
  ParamInfo info;
};
ParamFile open_param_file(const std::string& path, const char* method);

/// Rejects keys the schema does not know: a misspelt optional field must not silently fall back to
/// its default. "<file>: field <path>.<key>: unknown field (expected one of: ...)". With
/// `comments`, keys starting with '_' (notes for the reader) are allowed.
void only_keys(const Field& f, std::initializer_list<const char*> allowed, bool comments = false);

/// The load cell's heel-strike detector (gait_estimators.hpp) from a block of a parameter file ("heel_strike"
/// of MLCM files, "load_cell.detector" of phase files), force in N, time in s. Every key is optional and
/// keeps the value in `h`: on_delta, off_delta (< on_delta), release_time, min_interval, fz0_mode
/// ("fixed" | "startup"), fz0, calibration_time, calibration_max_spread, calibration_max_abs, fz_range
/// [min, max], stuck_time.
template <typename S>
void read_heel_strike(const Field& block, HeelStrikeParams<S>& h);
/// The same block as written (every key).
json heel_strike_json(const HeelStrikeParams<double>& h);

/// Writes text to `path` atomically (uniquely named temporary file in the same folder, then rename):
/// a failed write never leaves a half-written file behind. Replaces an existing file (the command
/// line checks --force before the work: io::check_output_free); ParamError on failure.
void write_file_atomic(const std::string& path, const std::string& text);

}  // namespace tandem::io::detail
