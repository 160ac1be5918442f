// A numeric table read from a delimited text file with one header line (CSV, TSV). The generic
// layer under the gait-data readers: it checks shape and cells and reports the file, line and column
// of any problem. It never guesses what a column means (that is the column map's job).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "tandem/io/errors.hpp"

namespace tandem::io {

struct Table {
  std::string path;
  std::vector<std::string> names;  ///< header, one per column
  Eigen::MatrixXd data;            ///< rows x columns
  std::vector<std::size_t> lines;  ///< file line number (1-based) of each row, for messages

  Eigen::Index rows() const { return data.rows(); }
  /// Index of a column by exact name; DataError naming the file and the column if absent.
  Eigen::Index col(const std::string& name) const;
  bool has(const std::string& name) const;
  Eigen::VectorXd column(const std::string& name) const { return data.col(col(name)); }
};

struct TableOptions {
  char delimiter = 0;            ///< 0: detect from the header (tab, comma or semicolon)
  bool allow_non_finite = false; ///< NaN cells ("nan", "NaN", empty) are an error unless allowed
  std::size_t skip_lines = 0;    ///< lines before the header (e.g. an OpenSim header)
  /// A last line without a line end is an error (the file may have been cut in the middle of a
  /// number, which would otherwise read as a shorter, valid value). The gait readers set this.
  bool require_final_newline = false;
};

/// Reads a whole table. Every row must have as many cells as the header, every cell must parse as a
/// number. Non-string-column text (a label column) is rejected: use the column map readers for those.
Table read_table(const std::string& path, const TableOptions& opt = {});

/// Parses table text (the file name is used in messages only).
Table parse_table(const std::string& text, const std::string& path, const TableOptions& opt = {});

}  // namespace tandem::io
