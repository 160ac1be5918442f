#include "tandem/runtime/log.hpp"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <type_traits>

#include "tandem/io/errors.hpp"
#include "tandem/io/files.hpp"

namespace tandem::runtime {

static_assert(sizeof(LogRecord) == 312, "LogRecord layout changed: bump kLogVersion");
static_assert(offsetof(LogRecord, checksum) == 308);
static_assert(std::is_trivially_copyable_v<LogRecord>);
static_assert(sizeof(LogHeader) == 256, "LogHeader layout changed: bump kLogVersion");
static_assert(std::is_trivially_copyable_v<LogHeader>);

void fill_sample(LogRecord& r, const Sample<double>& s) { copy_sample_channels(r, s); }

void fill_command(LogRecord& r, const Command<double>& c) {
  r.torque = c.torque;
  r.ref_angle = c.ref_angle;
  r.ref_velocity = c.ref_velocity;
  r.faults = c.faults;
  r.raw_angle = c.raw_angle;
  r.raw_velocity = c.raw_velocity;
  r.speed = c.speed;
  r.period = c.period;
  r.lag = c.lag;
  r.phase = c.phase;
  r.heel_strike = c.heel_strike ? 1u : 0u;
}

Sample<double> sample_of(const LogRecord& r) {
  Sample<double> s;
  copy_sample_channels(s, r);
  return s;
}

Command<double> command_of(const LogRecord& r) {
  Command<double> c;
  c.torque = r.torque;
  c.ref_angle = r.ref_angle;
  c.ref_velocity = r.ref_velocity;
  c.faults = r.faults;
  c.raw_angle = r.raw_angle;
  c.raw_velocity = r.raw_velocity;
  c.speed = r.speed;
  c.period = r.period;
  c.lag = r.lag;
  c.phase = r.phase;
  c.heel_strike = r.heel_strike != 0;
  return c;
}

namespace {
void copy_str(char* dst, std::size_t n, const std::string& s) {
  std::memset(dst, 0, n);
  std::memcpy(dst, s.data(), s.size() < n - 1 ? s.size() : n - 1);
}
std::uint32_t fnv1a32(const unsigned char* p, std::size_t n) {
  std::uint32_t h = 2166136261u;
  for (std::size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 16777619u;
  }
  return h;
}
[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw io::DataError(path + ": " + what);
}
}  // namespace

std::uint32_t record_checksum(const LogRecord& r) {
  unsigned char b[sizeof(LogRecord)];
  std::memcpy(b, &r, sizeof(LogRecord));
  return fnv1a32(b, offsetof(LogRecord, checksum));
}

LogHeader make_header(double rate_hz, bool virtual_clock, const std::string& controller, const std::string& backend,
                      const std::string& params_hash, const std::string& params_path, io::Side prosthetic_side) {
  LogHeader h;
  std::memcpy(h.magic, kLogMagic, sizeof(h.magic));
  h.rate_hz = rate_hz;
  h.flags = virtual_clock ? kLogFlagVirtualClock : 0u;
  if (prosthetic_side == io::Side::kLeft) h.flags |= kLogFlagProstheticLeft;
  if (prosthetic_side == io::Side::kRight) h.flags |= kLogFlagProstheticRight;
  copy_str(h.controller, sizeof(h.controller), controller);
  copy_str(h.backend, sizeof(h.backend), backend);
  copy_str(h.params_hash, sizeof(h.params_hash), params_hash);
  copy_str(h.params_path, sizeof(h.params_path), params_path);
  return h;
}

Log read_log(const std::string& path) {
  const std::string bytes = io::read_file(path, io::kMaxBinaryBytes, "a tandem run log");

  Log log;
  if (bytes.size() < sizeof(LogHeader))
    fail(path, "truncated: " + std::to_string(bytes.size()) + " bytes, shorter than the " +
                   std::to_string(sizeof(LogHeader)) + "-byte header (not a tandem log?)");
  std::memcpy(&log.header, bytes.data(), sizeof(LogHeader));
  const LogHeader& h = log.header;
  if (std::memcmp(h.magic, kLogMagic, sizeof(kLogMagic)) != 0) fail(path, "bad magic: not a tandem log");
  if (h.version != kLogVersion)
    fail(path, "unsupported log version " + std::to_string(h.version) + " (this build reads version " +
                   std::to_string(kLogVersion) + ")");
  if (h.header_size != sizeof(LogHeader) || h.record_size != sizeof(LogRecord))
    fail(path, "header: expected header_size 256 and record_size 312, got " + std::to_string(h.header_size) + " and " +
                   std::to_string(h.record_size) + " (corrupt header)");
  if (h.controller[sizeof(h.controller) - 1] != 0 || h.backend[sizeof(h.backend) - 1] != 0 ||
      h.params_hash[sizeof(h.params_hash) - 1] != 0 || h.params_path[sizeof(h.params_path) - 1] != 0)
    fail(path, "header: unterminated string field (corrupt header)");
  if (!(std::isfinite(h.rate_hz) && h.rate_hz > 0 && h.rate_hz <= 1e6))
    fail(path, "header: control rate " + io::format_number(h.rate_hz) + " Hz is outside (0, 1e6] Hz (corrupt header)");
  if (h.record_count == kLogUnclosed)
    fail(path, "the log was not closed by its writer (the run was interrupted); record count unknown");
  const std::size_t body = bytes.size() - sizeof(LogHeader);
  const std::size_t whole = body / sizeof(LogRecord);
  if (body % sizeof(LogRecord) != 0)
    fail(path, "truncated: " + std::to_string(body % sizeof(LogRecord)) + " bytes of a partial record at byte offset " +
                   std::to_string(sizeof(LogHeader) + whole * sizeof(LogRecord)));
  if (whole != h.record_count)
    fail(path, "truncated or extended: the header says " + std::to_string(h.record_count) + " records, the file holds " +
                   std::to_string(whole));
  log.records.resize(whole);
  if (whole) std::memcpy(log.records.data(), bytes.data() + sizeof(LogHeader), whole * sizeof(LogRecord));
  for (std::size_t i = 0; i < whole; ++i) {
    if (record_checksum(log.records[i]) != log.records[i].checksum)
      fail(path, "corrupt record " + std::to_string(i) + " at byte offset " +
                     std::to_string(sizeof(LogHeader) + i * sizeof(LogRecord)) + ": checksum mismatch");
    if (log.records[i].kind > static_cast<std::uint32_t>(RecordKind::kFault))
      fail(path, "corrupt record " + std::to_string(i) + ": unknown kind " + std::to_string(log.records[i].kind));
  }
  return log;
}

void write_log(const std::string& path, const LogHeader& header, const std::vector<LogRecord>& records) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) fail(path, "cannot create the log file");
  LogHeader h = header;
  h.record_count = records.size();
  bool ok = std::fwrite(&h, sizeof(h), 1, f) == 1;
  for (const LogRecord& r0 : records) {
    LogRecord r = r0;
    r.checksum = record_checksum(r);
    ok = ok && std::fwrite(&r, sizeof(r), 1, f) == 1;
  }
  ok = (std::fclose(f) == 0) && ok;
  if (!ok) fail(path, "write error");
}

LogWriter::LogWriter(const std::string& path, const LogHeader& header, std::size_t queue_capacity, bool replace)
    : path_(path), header_(header), queue_(queue_capacity) {
  f_ = std::fopen(path.c_str(), replace ? "wb" : "wbx");  // "x": fails if the file exists
  if (!f_) {
    const int e = errno;
    if (e == EEXIST) fail(path, "exists (give --force to replace it)");
    fail(path, std::string("cannot create the log file (") + std::strerror(e) + ")");
  }
  header_.record_count = kLogUnclosed;
  header_.dropped = 0;
  if (std::fwrite(&header_, sizeof(header_), 1, f_) != 1) {
    std::fclose(f_);
    f_ = nullptr;
    fail(path, "write error (header)");
  }
  thread_ = std::thread([this] { run(); });
}

LogWriter::~LogWriter() {
  try {
    close();
  } catch (...) {
    // a destructor must not throw; close() explicitly to see write errors
  }
}

void LogWriter::run() {
  LogRecord r;
  for (;;) {
    bool any = false;
    while (queue_.pop(r)) {
      any = true;
      r.checksum = record_checksum(r);
      if (std::fwrite(&r, sizeof(r), 1, f_) != 1) write_error_.store(true, std::memory_order_relaxed);
      written_.fetch_add(1, std::memory_order_release);
    }
    if (!any) {
      if (stop_.load(std::memory_order_acquire) && queue_.size() == 0) break;
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
  }
}

void LogWriter::close() {
  if (closed_) return;
  closed_ = true;
  stop_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
  bool ok = !write_error_.load();
  header_.record_count = written_.load();
  header_.dropped = queue_.dropped();
  ok = ok && std::fseek(f_, 0, SEEK_SET) == 0 && std::fwrite(&header_, sizeof(header_), 1, f_) == 1;
  ok = (std::fclose(f_) == 0) && ok;
  f_ = nullptr;
  if (!ok) fail(path_, "write error");
}

}  // namespace tandem::runtime
