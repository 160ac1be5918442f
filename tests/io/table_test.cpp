// The table reader parses each row in place; here it is compared with the reader it replaced (kept
// below as the reference: every row split into trimmed strings, every cell read by strtod) on every
// text table the repository ships (data/**/*.csv, .mot, .sto, .txt) and on variants of each that a
// user's file may have: CRLF line ends, quoted and padded cells, blank lines, a bad number, an empty
// cell, a row with a cell too many, a file cut in the middle of a row, a missing final line end. The
// same table (names, line numbers, every cell bit for bit) or the same error message (file:line,
// column, cell).
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tandem/io/files.hpp"
#include "tandem/io/table.hpp"
#include "test_util.hpp"

namespace tandem::io {
namespace {

// ---- the reference: the string-splitting reader ----

std::string ref_trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r' || s[b] == '"')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r' || s[e - 1] == '"')) --e;
  return s.substr(b, e - b);
}

std::vector<std::string> ref_split(const std::string& line, char d) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == d) {
      out.push_back(ref_trim(cur));
      cur.clear();
    } else {
      cur.push_back(c);
    }
  }
  out.push_back(ref_trim(cur));
  return out;
}

Table ref_parse_table(const std::string& text, const std::string& path, const TableOptions& opt) {
  Table t;
  t.path = path;
  std::istringstream in(text);
  std::string line;
  std::size_t lineno = 0;
  for (std::size_t i = 0; i < opt.skip_lines; ++i) {
    if (!std::getline(in, line)) throw DataError(path + ": file ends before its header (line " + std::to_string(i + 1) + ")");
    ++lineno;
  }
  do {
    if (!std::getline(in, line)) throw DataError(path + ": empty file (no header line)");
    ++lineno;
  } while (ref_trim(line).empty());
  char d = opt.delimiter;
  if (d == 0) d = line.find('\t') != std::string::npos ? '\t' : (line.find(',') != std::string::npos ? ',' : ';');
  t.names = ref_split(line, d);
  if (d == '\t' && t.names.size() == 1) t.names = ref_split(line, ' ');
  for (std::size_t c = 0; c < t.names.size(); ++c)
    if (t.names[c].empty())
      throw DataError(path + ":" + std::to_string(lineno) + ": empty column name in header (column " + std::to_string(c + 1) + ")");
  const std::size_t ncol = t.names.size();
  std::vector<double> cells;
  std::size_t nrows = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (ref_trim(line).empty()) continue;
    const std::vector<std::string> f = ref_split(line, d);
    if (f.size() != ncol)
      throw DataError(path + ":" + std::to_string(lineno) + ": expected " + std::to_string(ncol) + " cells, got " +
                      std::to_string(f.size()));
    for (std::size_t c = 0; c < ncol; ++c) {
      const std::string& s = f[c];
      double v = 0;
      bool ok = false;
      if (s.empty() || s == "nan" || s == "NaN" || s == "NAN" || s == "-nan") {
        v = std::nan("");
        ok = true;
      } else {
        const char* b = s.c_str();
        char* e = nullptr;
        errno = 0;
        v = std::strtod(b, &e);
        ok = e != b && *e == '\0' && errno != ERANGE;
      }
      if (!ok)
        throw DataError(path + ":" + std::to_string(lineno) + ": column \"" + t.names[c] + "\": not a number: \"" + s + "\"");
      if (!std::isfinite(v) && !opt.allow_non_finite)
        throw DataError(path + ":" + std::to_string(lineno) + ": column \"" + t.names[c] + "\": non-finite value \"" + s + "\"");
      cells.push_back(v);
    }
    t.lines.push_back(lineno);
    ++nrows;
  }
  if (nrows == 0) throw DataError(path + ": header but no data rows");
  if (opt.require_final_newline && !text.empty() && text.back() != '\n')
    throw DataError(path + ":" + std::to_string(t.lines.back()) +
                    ": last line has no line end: the file may be truncated (cut in the middle of a row)");
  t.data.resize(static_cast<Eigen::Index>(nrows), static_cast<Eigen::Index>(ncol));
  for (std::size_t r = 0; r < nrows; ++r)
    for (std::size_t c = 0; c < ncol; ++c)
      t.data(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = cells[r * ncol + c];
  return t;
}

// ---- the comparison ----

/// "ok" and the table, or the error message.
struct Outcome {
  std::string error;
  Table table;
};

template <typename Parse>
Outcome run(Parse parse, const std::string& text, const TableOptions& o) {
  Outcome r;
  try {
    r.table = parse(text, "f.csv", o);
  } catch (const DataError& e) {
    r.error = e.what();
  }
  return r;
}

/// Empty when both readers agree, else what differs.
std::string compare(const std::string& text, const TableOptions& o) {
  const Outcome a = run(parse_table, text, o), b = run(ref_parse_table, text, o);
  if (a.error != b.error) return "error \"" + a.error + "\" vs reference \"" + b.error + "\"";
  if (!a.error.empty()) return "";
  if (a.table.names != b.table.names) return "names differ";
  if (a.table.lines != b.table.lines) return "line numbers differ";
  if (a.table.data.rows() != b.table.data.rows() || a.table.data.cols() != b.table.data.cols()) return "shape differs";
  if (a.table.data.size() > 0 &&
      std::memcmp(a.table.data.data(), b.table.data.data(), sizeof(double) * static_cast<std::size_t>(a.table.data.size())) != 0)
    return "cells differ";
  return "";
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  std::string out;
  std::size_t b = 0;
  for (std::size_t e; (e = s.find(from, b)) != std::string::npos; b = e + from.size()) out.append(s, b, e - b).append(to);
  return out.append(s, b);
}

/// The offset of the start of line `k` (0-based) of the text, or its size.
std::size_t line_start(const std::string& s, std::size_t k) {
  std::size_t p = 0;
  for (std::size_t i = 0; i < k && p < s.size(); ++i) {
    const std::size_t nl = s.find('\n', p);
    p = nl == std::string::npos ? s.size() : nl + 1;
  }
  return p;
}

TEST(Table, ReadsEveryBundledTableAsTheStringSplittingReaderDid) {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(test::repo_path("data"))) {
    const std::string x = e.path().extension().string();
    if (e.is_regular_file() && (x == ".csv" || x == ".mot" || x == ".sto" || x == ".txt" || x == ".tsv"))
      files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 15u);
  int tables = 0, errors = 0, cases = 0;
  for (const std::string& path : files) {
    const std::string text = read_file(path, kMaxTextTableBytes, "a table");
    // The readers' options: OpenSim files skip their header (io/opensim.cpp), tab-delimited.
    std::vector<TableOptions> opts(2);
    opts[1].allow_non_finite = true;
    opts[1].require_final_newline = true;
    if (const std::size_t eh = text.find("endheader"); eh != std::string::npos) {
      for (TableOptions& o : opts) {
        o.skip_lines = static_cast<std::size_t>(std::count(text.begin(), text.begin() + static_cast<long>(eh), '\n')) + 1;
        o.delimiter = '\t';
      }
    }
    const std::size_t first_row = opts[0].skip_lines + 1;  // the line after the header (no blank lines there)
    const std::size_t row = line_start(text, first_row + 7);  // a data row well inside
    const std::size_t row_end = text.find('\n', row);
    const std::size_t h = line_start(text, opts[0].skip_lines);
    const std::string header = text.substr(h, text.find('\n', h) - h);
    const char d = opts[0].delimiter ? opts[0].delimiter
                                     : header.find('\t') != std::string::npos ? '\t'
                                                                              : header.find(',') != std::string::npos ? ',' : ';';
    std::vector<std::pair<std::string, std::string>> variants = {
        {"as shipped", text},
        {"CRLF", replace_all(text, "\n", "\r\n")},
        {"quoted and padded cells", replace_all(replace_all(text, std::string(1, d), std::string("\" ") + d + " \""), "\n", "\"\n\"")},
        {"blank lines", replace_all(text, "\n", "\n \r\n\n")},
        {"no final line end", text.substr(0, text.size() - 1)},
        {"cut in a row", text.substr(0, row + 3)},
    };
    if (row_end != std::string::npos) {
      const std::size_t cell = text.find(d, row);  // the end of the row's first cell
      std::string bad = text, empty = text, more = text, inf = text;
      bad.insert(cell, "x1");
      empty.replace(row, cell - row, "");
      more.insert(row_end, std::string(1, d) + "1");
      inf.replace(row, cell - row, "-inf");
      variants.insert(variants.end(), {{"a bad number", bad}, {"an empty cell", empty}, {"a cell too many", more}, {"inf", inf}});
    }
    for (const auto& [what, v] : variants)
      for (const TableOptions& o : opts) {
        const std::string diff = compare(v, o);
        EXPECT_EQ(diff, "") << path << ", " << what << ", allow_non_finite " << o.allow_non_finite;
        ++cases;
        (run(parse_table, v, o).error.empty() ? tables : errors)++;
      }
  }
  std::printf("[ table ] %zu files, %d cases: %d tables, %d errors, all as the reference\n", files.size(), cases, tables,
              errors);
  EXPECT_GT(tables, 3 * static_cast<int>(files.size()));  // both outcomes are exercised
  EXPECT_GT(errors, 3 * static_cast<int>(files.size()));
}

}  // namespace
}  // namespace tandem::io
