#include "tandem/io/files.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <system_error>

#include "tandem/io/errors.hpp"
#include "tandem/io/params.hpp"

namespace tandem::io {

namespace fs = std::filesystem;

// ---- ranges -------------------------------------------------------------------------------------

Range Range::in_unit(double factor, std::string new_unit) const {
  return {lo / factor, hi / factor, lo_open, std::move(new_unit)};
}

bool Range::contains(double v) const {
  if (!std::isfinite(v)) return false;
  return (lo_open ? v > lo : v >= lo) && v <= hi;
}

std::string format_number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

std::string Range::text() const {
  std::string t = std::string(lo_open ? "(" : "[") + format_number(lo) + ", " + format_number(hi) + "]";
  if (!unit.empty()) t += " " + unit;
  return t;
}

std::string range_message(const Range& r, double v) {
  return "expected a number in " + r.text() + ", got " + format_number(v);
}

// ---- inputs ------------------------------------------------------------------------------------

namespace {

std::string mib(std::size_t n) {
  char b[32];
  std::snprintf(b, sizeof b, "%.0f MiB", static_cast<double>(n) / (1024.0 * 1024.0));
  return b;
}

}  // namespace

std::string read_file(const std::string& path, std::size_t max_bytes, const std::string& what) {
  if (path.empty()) throw DataError("empty file name (expected " + what + ")");
  // open first, then fstat the open descriptor: no window between the check and the read
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    const int e = errno;
    throw DataError(path + ": cannot open file (" + std::strerror(e) + ")");
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw DataError(path + ": cannot open file (" + std::strerror(errno) + ")");
  if (S_ISDIR(st.st_mode)) throw DataError(path + ": is a directory, expected " + what);
  if (!S_ISREG(st.st_mode)) throw DataError(path + ": is not a regular file, expected " + what);
  const auto size = static_cast<std::size_t>(st.st_size);
  if (size > max_bytes)
    throw DataError(path + ": " + std::to_string(size) + " bytes, more than the " + mib(max_bytes) + " limit for " + what);
  std::string out(size, '\0');
  std::size_t got = 0;
  while (got < size) {
    const ssize_t n = ::read(fd, out.data() + got, size - got);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw DataError(path + ": read error (" + std::string(std::strerror(errno)) + ")");
    }
    if (n == 0) break;  // shrank while reading
    got += static_cast<std::size_t>(n);
  }
  out.resize(got);
  return out;
}

std::string absolute_path(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::weakly_canonical(fs::absolute(path, ec), ec);
  if (ec) p = fs::absolute(path, ec).lexically_normal();
  return p.string();
}

bool same_file(const std::string& a, const std::string& b) {
  if (a.empty() || b.empty()) return false;
  std::error_code ec;
  const bool eq = fs::equivalent(a, b, ec);
  return !ec && eq;
}

UsedFile used_file(const std::string& role, const std::string& path) {
  try {
    return {role, absolute_path(path), file_hash(path)};
  } catch (const ParamError& e) {
    throw DataError(e.what());
  }
}

std::string provenance(const std::string& role, const std::string& path) {
  const UsedFile u = used_file(role, path);
  return u.role + " " + u.path + " (hash " + u.hash + ")";
}

void refuse_same_file(const std::string& output, const std::vector<std::pair<std::string, std::string>>& inputs) {
  for (const auto& [role, in] : inputs)
    if (same_file(output, in))
      throw DataError(output + ": is also the " + role + " input (" + in +
                      "): an output never replaces one of its own inputs");
}

void refuse_output_is_input(const std::string& out_option, const std::string& out,
                            const std::vector<std::pair<std::string, std::string>>& option_and_input) {
  for (const auto& [opt, in] : option_and_input)
    if (same_file(out, in))
      throw OptionError(out_option + " " + out + " and " + opt + " " + in +
                        " are the same file: an output never replaces one of the run's inputs");
}

void check_output_free(const std::string& path, Overwrite ow) {
  std::error_code ec;
  if (ow == Overwrite::kRefuse && fs::symlink_status(path, ec).type() != fs::file_type::not_found && !ec)
    throw DataError(path + ": exists (give --force to replace it)");
}

// ---- outputs -----------------------------------------------------------------------------------

namespace {

std::atomic<unsigned> g_counter{0};

/// ".<name>.tmp-<pid>-<n>" beside `target`.
fs::path temp_sibling(const fs::path& target) {
  fs::path parent = target.parent_path();
  if (parent.empty()) parent = ".";
  const std::string name = target.filename().string();
  return parent / ("." + name + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(g_counter.fetch_add(1)));
}

/// rename(2) that refuses to replace (RENAME_NOREPLACE; link+unlink for files where the filesystem
/// lacks it). Returns 0 or an errno value (EEXIST when the target exists).
int rename_noreplace(const fs::path& from, const fs::path& to, bool is_dir) {
#ifdef RENAME_NOREPLACE
  if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_NOREPLACE) == 0) return 0;
  if (errno != EINVAL && errno != ENOSYS) return errno;
#endif
  if (!is_dir) {
    if (::link(from.c_str(), to.c_str()) != 0) return errno;
    ::unlink(from.c_str());
    return 0;
  }
  std::error_code ec;
  if (fs::symlink_status(to, ec).type() != fs::file_type::not_found) return EEXIST;
  return ::rename(from.c_str(), to.c_str()) == 0 ? 0 : errno;
}

}  // namespace

void write_file_atomic(const std::string& path, const std::string& text, Overwrite ow) {
  const fs::path target(path);
  if (target.filename().empty()) throw DataError(path + ": not a file name");
  std::error_code ec;
  const auto st = fs::symlink_status(target, ec);
  if (st.type() == fs::file_type::directory) throw DataError(path + ": is a directory, not replaced by a file");
  if (ow == Overwrite::kRefuse && st.type() != fs::file_type::not_found)
    throw DataError(path + ": exists (give --force to replace it)");
  const fs::path parent = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  if (!fs::is_directory(parent, ec)) throw DataError(path + ": folder " + parent.string() + " does not exist");
  const fs::path tmp = temp_sibling(target);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw DataError(path + ": cannot write file (" + std::string(std::strerror(errno)) + ")");
  bool ok = true;
  std::size_t done = 0;
  while (ok && done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) ok = false;
    else done += static_cast<std::size_t>(n);
  }
  const int werr = ok ? 0 : errno;
  ok = (::close(fd) == 0) && ok;
  if (!ok) {
    ::unlink(tmp.c_str());
    throw DataError(path + ": write failed (" + std::string(std::strerror(werr ? werr : EIO)) + ")");
  }
  int rc = 0;
  if (ow == Overwrite::kReplace)
    rc = ::rename(tmp.c_str(), target.c_str()) == 0 ? 0 : errno;
  else
    rc = rename_noreplace(tmp, target, false);
  if (rc != 0) {
    ::unlink(tmp.c_str());
    if (rc == EEXIST) throw DataError(path + ": exists (give --force to replace it)");
    throw DataError(path + ": cannot write file (" + std::string(std::strerror(rc)) + ")");
  }
}

StagedDirectory::StagedDirectory(std::string target, Overwrite ow, std::string marker)
    : target_(std::move(target)), marker_(std::move(marker)), ow_(ow) {
  const fs::path t(target_);
  if (t.filename().empty() && t.has_parent_path()) target_ = t.parent_path().string();  // "dir/" -> "dir"
  std::error_code ec;
  const auto st = fs::symlink_status(target_, ec);
  if (st.type() != fs::file_type::not_found) {
    if (ow_ == Overwrite::kRefuse) throw DataError(target_ + ": exists (give --force to replace it)");
    if (st.type() != fs::file_type::directory)
      throw DataError(target_ + ": exists and is not a directory: not replaced, even with --force");
    const bool empty = fs::is_empty(target_, ec);
    if (!empty && !fs::exists(fs::path(target_) / marker_, ec))
      throw DataError(target_ + ": exists and holds no " + marker_ + ": not a directory tandem wrote, not replaced "
                      "even with --force");
  }
  const fs::path parent = fs::path(target_).parent_path();
  if (!parent.empty()) {
    fs::create_directories(parent, ec);
    if (ec) throw DataError(target_ + ": cannot create folder " + parent.string() + ": " + ec.message());
  }
  for (int attempt = 0; attempt < 100; ++attempt) {
    const fs::path tmp = temp_sibling(fs::path(target_));
    if (::mkdir(tmp.c_str(), 0755) == 0) {
      tmp_ = tmp.string();
      return;
    }
    if (errno != EEXIST) throw DataError(target_ + ": cannot create directory (" + std::string(std::strerror(errno)) + ")");
  }
  throw DataError(target_ + ": cannot create a temporary directory beside it");
}

StagedDirectory::~StagedDirectory() {
  if (committed_ || tmp_.empty()) return;
  std::error_code ec;
  fs::remove_all(tmp_, ec);
}

void StagedDirectory::commit() {
  if (committed_) return;
  const fs::path from(tmp_), to(target_);
  std::error_code ec;
  const bool exists = fs::symlink_status(to, ec).type() != fs::file_type::not_found;
  if (!exists || ow_ == Overwrite::kRefuse) {
    const int rc = rename_noreplace(from, to, true);
    if (rc == EEXIST) throw DataError(target_ + ": exists (give --force to replace it)");
    if (rc != 0) throw DataError(target_ + ": cannot create directory (" + std::string(std::strerror(rc)) + ")");
    committed_ = true;
    return;
  }
  // Replace: the same checks as at construction (the folder may have changed meanwhile), then swap
  // the two atomically and remove the old one, which now has the temporary name.
  if (!fs::is_directory(to, ec)) throw DataError(target_ + ": exists and is not a directory: not replaced, even with --force");
  if (!fs::is_empty(to, ec) && !fs::exists(to / marker_, ec))
    throw DataError(target_ + ": exists and holds no " + marker_ + ": not a directory tandem wrote, not replaced even with --force");
#ifdef RENAME_EXCHANGE
  if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_EXCHANGE) == 0) {
    committed_ = true;
    fs::remove_all(from, ec);
    return;
  }
#endif
  // no atomic exchange on this filesystem: move the old one aside first
  const fs::path old = temp_sibling(to);
  if (::rename(to.c_str(), old.c_str()) != 0) throw DataError(target_ + ": cannot replace (" + std::string(std::strerror(errno)) + ")");
  if (::rename(from.c_str(), to.c_str()) != 0) {
    const int e = errno;
    ::rename(old.c_str(), to.c_str());
    throw DataError(target_ + ": cannot replace (" + std::string(std::strerror(e)) + ")");
  }
  committed_ = true;
  fs::remove_all(old, ec);
}

}  // namespace tandem::io
