#include "tandem/io/table.hpp"

#include "tandem/io/files.hpp"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace tandem::io {

Eigen::Index Table::col(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<Eigen::Index>(i);
  throw DataError(path + ": no column \"" + name + "\"");
}

bool Table::has(const std::string& name) const {
  for (const auto& n : names)
    if (n == name) return true;
  return false;
}

namespace {

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r' || s[b] == '"')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r' || s[e - 1] == '"')) --e;
  return s.substr(b, e - b);
}

std::vector<std::string> split(const std::string& line, char d) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == d) {
      out.push_back(trim(cur));
      cur.clear();
    } else {
      cur.push_back(c);
    }
  }
  out.push_back(trim(cur));
  return out;
}

}  // namespace

Table parse_table(const std::string& text, const std::string& path, const TableOptions& opt) {
  Table t;
  t.path = path;
  std::istringstream in(text);
  std::string line;
  std::size_t lineno = 0;
  for (std::size_t i = 0; i < opt.skip_lines; ++i) {
    if (!std::getline(in, line)) throw DataError(path + ": file ends before its header (line " + std::to_string(i + 1) + ")");
    ++lineno;
  }
  // header
  do {
    if (!std::getline(in, line)) throw DataError(path + ": empty file (no header line)");
    ++lineno;
  } while (trim(line).empty());
  char d = opt.delimiter;
  if (d == 0) d = line.find('\t') != std::string::npos ? '\t' : (line.find(',') != std::string::npos ? ',' : ';');
  t.names = split(line, d);
  if (d == '\t' && t.names.size() == 1) t.names = split(line, ' ');
  for (std::size_t c = 0; c < t.names.size(); ++c)
    if (t.names[c].empty())
      throw DataError(path + ":" + std::to_string(lineno) + ": empty column name in header (column " + std::to_string(c + 1) + ")");
  const std::size_t ncol = t.names.size();
  std::vector<double> cells;
  std::size_t nrows = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (trim(line).empty()) continue;
    const std::vector<std::string> f = split(line, d);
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

Table read_table(const std::string& path, const TableOptions& opt) {
  return parse_table(read_file(path, kMaxTextTableBytes, "a text table (CSV, TSV)"), path, opt);
}

}  // namespace tandem::io
