#include "tandem/io/table.hpp"

#include <algorithm>
#include <cerrno>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>

#include "tandem/io/files.hpp"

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

bool pad(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '"'; }

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && pad(s[b])) ++b;
  while (e > b && pad(s[e - 1])) --e;
  return s.substr(b, e - b);
}

/// The header's cells (the header is split once; data rows are parsed in place below).
std::vector<std::string> split(const std::string& line, char d) {
  std::vector<std::string> out;
  std::size_t b = 0;
  for (std::size_t e; (e = line.find(d, b)) != std::string::npos; b = e + 1) out.push_back(trim(line.substr(b, e - b)));
  out.push_back(trim(line.substr(b)));
  return out;
}

/// A view [b, e) of the text.
struct Span {
  const char* b = nullptr;
  const char* e = nullptr;
  bool empty() const { return b == e; }
  std::string str() const { return std::string(b, e); }
  bool is(const char* lit) const {
    const std::size_t n = std::char_traits<char>::length(lit);
    return static_cast<std::size_t>(e - b) == n && std::equal(b, e, lit);
  }
};

Span trimmed(Span s) {
  while (s.b < s.e && pad(*s.b)) ++s.b;
  while (s.e > s.b && pad(s.e[-1])) --s.e;
  return s;
}

/// Lines as std::getline gives them: split at '\n' (not included); a last line without a line end
/// is a line, a text that ends with '\n' has no empty line after it.
class Lines {
 public:
  explicit Lines(const std::string& text) : p_(text.data()), end_(text.data() + text.size()) {}
  bool next(Span& line) {
    if (p_ == end_) return false;
    const void* nl = std::memchr(p_, '\n', static_cast<std::size_t>(end_ - p_));
    line.b = p_;
    line.e = nl ? static_cast<const char*>(nl) : end_;
    p_ = nl ? line.e + 1 : end_;
    return true;
  }

 private:
  const char* p_;
  const char* end_;
};

/// A cell as strtod reads it: the whole (trimmed) cell must be the number, and a result out of
/// the double range (ERANGE: overflow, underflow, subnormal) is refused. std::from_chars takes the
/// common case (a finite decimal number of normal size) in place; everything else (a '+' sign, hex,
/// inf, a subnormal, a malformed cell, ...) goes to strtod on a copy of the cell, as before.
bool parse_number(Span s, double& v) {
  const auto r = std::from_chars(s.b, s.e, v);
  if (r.ec == std::errc() && r.ptr == s.e && std::isfinite(v) && (v == 0 || std::fabs(v) > DBL_MIN)) return true;
  const std::string c = s.str();
  const char* b = c.c_str();
  char* e = nullptr;
  errno = 0;
  v = std::strtod(b, &e);
  return e != b && *e == '\0' && errno != ERANGE;
}

}  // namespace

Table parse_table(const std::string& text, const std::string& path, const TableOptions& opt) {
  Table t;
  t.path = path;
  Lines in(text);
  Span line;
  std::size_t lineno = 0;
  for (std::size_t i = 0; i < opt.skip_lines; ++i) {
    if (!in.next(line)) throw DataError(path + ": file ends before its header (line " + std::to_string(i + 1) + ")");
    ++lineno;
  }
  // header
  do {
    if (!in.next(line)) throw DataError(path + ": empty file (no header line)");
    ++lineno;
  } while (trimmed(line).empty());
  const std::string header = line.str();
  char d = opt.delimiter;
  if (d == 0) d = header.find('\t') != std::string::npos ? '\t' : (header.find(',') != std::string::npos ? ',' : ';');
  t.names = split(header, d);
  if (d == '\t' && t.names.size() == 1) t.names = split(header, ' ');
  for (std::size_t c = 0; c < t.names.size(); ++c)
    if (t.names[c].empty())
      throw DataError(path + ":" + std::to_string(lineno) + ": empty column name in header (column " + std::to_string(c + 1) + ")");
  const std::size_t ncol = t.names.size();
  // At most one row per remaining line: the cells go straight into the matrix (no growing buffer).
  const char* rest = line.e == text.data() + text.size() ? line.e : line.e + 1;  // after the header's line end
  const std::size_t max_rows = static_cast<std::size_t>(std::count(rest, text.data() + text.size(), '\n')) +
                               (text.empty() || text.back() == '\n' ? 0 : 1);
  t.data.resize(static_cast<Eigen::Index>(max_rows), static_cast<Eigen::Index>(ncol));
  t.lines.reserve(max_rows);
  std::size_t nrows = 0;
  while (in.next(line)) {
    ++lineno;
    if (trimmed(line).empty()) continue;
    const std::size_t got = static_cast<std::size_t>(std::count(line.b, line.e, d)) + 1;
    if (got != ncol)
      throw DataError(path + ":" + std::to_string(lineno) + ": expected " + std::to_string(ncol) + " cells, got " +
                      std::to_string(got));
    const char* p = line.b;
    for (std::size_t c = 0; c < ncol; ++c) {
      const char* q = c + 1 < ncol ? static_cast<const char*>(std::memchr(p, d, static_cast<std::size_t>(line.e - p))) : line.e;
      const Span s = trimmed({p, q});
      p = q + 1;
      double v = 0;
      bool ok = false;
      if (s.empty() || s.is("nan") || s.is("NaN") || s.is("NAN") || s.is("-nan")) {
        v = std::nan("");
        ok = true;
      } else {
        ok = parse_number(s, v);
      }
      if (!ok)
        throw DataError(path + ":" + std::to_string(lineno) + ": column \"" + t.names[c] + "\": not a number: \"" + s.str() +
                        "\"");
      if (!std::isfinite(v) && !opt.allow_non_finite)
        throw DataError(path + ":" + std::to_string(lineno) + ": column \"" + t.names[c] + "\": non-finite value \"" +
                        s.str() + "\"");
      t.data(static_cast<Eigen::Index>(nrows), static_cast<Eigen::Index>(c)) = v;
    }
    t.lines.push_back(lineno);
    ++nrows;
  }
  if (nrows == 0) throw DataError(path + ": header but no data rows");
  if (opt.require_final_newline && !text.empty() && text.back() != '\n')
    throw DataError(path + ":" + std::to_string(t.lines.back()) +
                    ": last line has no line end: the file may be truncated (cut in the middle of a row)");
  if (nrows < max_rows) t.data = t.data.topRows(static_cast<Eigen::Index>(nrows)).eval();  // blank lines
  return t;
}

Table read_table(const std::string& path, const TableOptions& opt) {
  return parse_table(read_file(path, kMaxTextTableBytes, "a text table (CSV, TSV)"), path, opt);
}

}  // namespace tandem::io
