// Binary run log (docs/runtime.md, "Log format"): a versioned header and fixed-size records, one per
// control tick (sample in, command out, timing) plus supervisor fault events. Written by a writer
// thread fed through a lock-free SPSC queue (no file I/O, no allocation on the control thread); read
// back bit-exactly by read_log(), which `tandem run --backend replay` (and the later `tandem replay`)
// use.
#pragma once

#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "tandem/core/types.hpp"
#include "tandem/io/side.hpp"
#include "tandem/runtime/spsc_queue.hpp"

namespace tandem::runtime {

static_assert(std::endian::native == std::endian::little, "the log format is little-endian");

inline constexpr char kLogMagic[8] = {'T', 'N', 'D', 'M', 'L', 'O', 'G', '\0'};
inline constexpr std::uint32_t kLogVersion = 1;
/// record_count of a log whose writer has not closed it (crashed or still running).
inline constexpr std::uint64_t kLogUnclosed = ~std::uint64_t(0);

enum class RecordKind : std::uint32_t {
  kTick = 0,   ///< one control tick: sample, command, timing
  kFault = 1,  ///< a supervisor fault-log entry (faults = cause, phase = FaultLogKind, torque = value)
};

/// One record, 312 bytes, no padding (checked by static_asserts in log.cpp). All doubles in SI.
struct LogRecord {
  std::uint32_t kind = 0;         ///< RecordKind
  std::uint32_t seq = 0;          ///< sample sequence number
  std::uint64_t tick = 0;         ///< loop tick index
  double t = 0;                   ///< s, sample timestamp
  double human_angle[kMaxHumanJoints] = {};
  double human_velocity[kMaxHumanJoints] = {};
  double human_accel[kMaxHumanJoints] = {};
  double thigh_angle = 0;
  double load_fz = 0;
  double motor_angle = 0;
  double motor_velocity = 0;
  std::uint32_t estop = 0;
  std::uint32_t faults = 0;       ///< Command::faults (kTick) or the fault-log cause (kFault)
  double torque = 0;              ///< N m, the command sent (after the supervisor)
  double ref_angle = 0;
  double ref_velocity = 0;
  double raw_angle = 0;
  double raw_velocity = 0;
  double speed = 0;
  double period = 0;
  double lag = 0;
  std::int32_t phase = -1;
  std::uint32_t heel_strike = 0;
  std::int64_t latency_ns = 0;    ///< wake-up time - deadline (0 with the virtual clock)
  std::int64_t finish_ns = 0;     ///< end of the tick's work - deadline, of the previous tick
  std::uint32_t supervisor_mode = 0;  ///< SupervisorMode after this step
  std::uint32_t active = 0;           ///< index of the active controller in the fallback chain
  std::uint32_t reserved = 0;
  std::uint32_t checksum = 0;     ///< FNV-1a 32 of the 308 bytes before it (set by the writer)
};

/// Copies the sensor channels between any two sample-shaped structs with the same field names
/// (Sample<double>, LogRecord, the C ABI's tandem_sample); estop converts between bool and integer.
template <typename To, typename From>
void copy_sample_channels(To& dst, const From& src) {
  dst.t = src.t;
  dst.seq = src.seq;
  for (int j = 0; j < kMaxHumanJoints; ++j) {
    dst.human_angle[j] = src.human_angle[j];
    dst.human_velocity[j] = src.human_velocity[j];
    dst.human_accel[j] = src.human_accel[j];
  }
  dst.thigh_angle = src.thigh_angle;
  dst.load_fz = src.load_fz;
  dst.motor_angle = src.motor_angle;
  dst.motor_velocity = src.motor_velocity;
  dst.estop = static_cast<decltype(dst.estop)>(src.estop != 0);
}

void fill_sample(LogRecord& r, const Sample<double>& s);
void fill_command(LogRecord& r, const Command<double>& c);
Sample<double> sample_of(const LogRecord& r);
Command<double> command_of(const LogRecord& r);

/// File header, 256 bytes.
struct LogHeader {
  char magic[8] = {};
  std::uint32_t version = kLogVersion;
  std::uint32_t header_size = 256;
  std::uint32_t record_size = 312;
  std::uint32_t flags = 0;              ///< bit 0: virtual clock; bits 1-2: prosthetic side (log_prosthetic_side)
  double rate_hz = 0;                   ///< control rate
  std::uint64_t record_count = kLogUnclosed;
  std::uint64_t dropped = 0;            ///< records the control thread could not queue (queue full)
  char controller[32] = {};             ///< controller name
  char backend[16] = {};                ///< "sim", "replay", ...
  char params_hash[24] = {};            ///< FNV-1a 64 hex of the parameter file
  char params_path[136] = {};           ///< as given (truncated)
};
inline constexpr std::uint32_t kLogFlagVirtualClock = 1u;
/// The prosthetic side of the run in the header's flags: bit 1 left, bit 2 right, neither: not
/// recorded (logs written before the side was recorded read as unknown).
inline constexpr std::uint32_t kLogFlagProstheticLeft = 2u;
inline constexpr std::uint32_t kLogFlagProstheticRight = 4u;
/// The prosthetic side a header records; io::Side::kNone when it records none (or both bits, which
/// no writer sets).
inline io::Side log_prosthetic_side(const LogHeader& h) {
  const std::uint32_t b = h.flags & (kLogFlagProstheticLeft | kLogFlagProstheticRight);
  return b == kLogFlagProstheticLeft ? io::Side::kLeft : b == kLogFlagProstheticRight ? io::Side::kRight : io::Side::kNone;
}

/// Fills magic/version/sizes and copies the strings (truncated to fit, NUL-terminated);
/// `prosthetic_side` kNone records no side.
LogHeader make_header(double rate_hz, bool virtual_clock, const std::string& controller, const std::string& backend,
                      const std::string& params_hash, const std::string& params_path,
                      io::Side prosthetic_side = io::Side::kNone);

std::uint32_t record_checksum(const LogRecord& r);

struct Log {
  LogHeader header;
  std::vector<LogRecord> records;
};

/// Reads a whole log. Throws io::DataError naming the file and the problem: missing file, bad magic,
/// unsupported version or sizes, unclosed log, truncated (byte offset), record count mismatch,
/// checksum mismatch (record index and offset).
Log read_log(const std::string& path);

/// Writes a whole log at once (tests, tools; not the control thread).
void write_log(const std::string& path, const LogHeader& header, const std::vector<LogRecord>& records);

/// Writer thread fed by a lock-free SPSC queue. push() is the only call of the control thread.
class LogWriter {
 public:
  /// Opens (truncates) the file and writes the header (record_count = kLogUnclosed); starts the
  /// thread. Throws io::DataError if the file cannot be opened.
  /// Opens `path` for writing; with `replace` false an existing file is an io::DataError (the file is
  /// created exclusively: never a truncated recording).
  LogWriter(const std::string& path, const LogHeader& header, std::size_t queue_capacity = 1 << 14, bool replace = true);
  ~LogWriter();  ///< close() if not done
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  /// Control thread: queue one record. false when the queue is full (counted, never blocks).
  bool push(const LogRecord& r) { return queue_.push(r); }
  /// Stops the thread after draining the queue, rewrites the header with record_count and dropped,
  /// closes the file. Throws io::DataError on a write error. Idempotent.
  void close();

  std::uint64_t dropped() const { return queue_.dropped(); }
  std::uint64_t written() const { return written_.load(std::memory_order_acquire); }

 private:
  void run();
  std::string path_;
  LogHeader header_;
  SpscQueue<LogRecord> queue_;
  std::FILE* f_ = nullptr;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> written_{0};
  std::atomic<bool> write_error_{false};
  bool closed_ = false;
};

}  // namespace tandem::runtime
