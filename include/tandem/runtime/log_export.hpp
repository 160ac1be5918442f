// Run logs as text for any tool (`tandem log export`, the Python module's read_log; docs/runtime.md,
// "Log format"): the fields of LogRecord described once (name, unit, offset, type), and writers of
// the tick records as CSV or OpenSim Storage (.sto) and of the supervisor fault events as CSV.
// Not real-time code: the log is read first (read_log), then each output is written whole through
// io::write_file_atomic (a failed export leaves no partial file; an existing file is replaced only
// with io::Overwrite::kReplace).
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "tandem/io/files.hpp"
#include "tandem/runtime/log.hpp"

namespace tandem::runtime {

/// One field of LogRecord.
struct LogField {
  const char* name;    ///< as in LogRecord
  const char* unit;    ///< SI unit, the suffix of its export column ("" for counts, bits, indices)
  std::size_t offset;  ///< offsetof(LogRecord, name)
  char type;           ///< 'd' double, 'I' uint32, 'i' int32, 'Q' uint64, 'q' int64
  int count;           ///< array length (kMaxHumanJoints for the human channels), else 1
};

inline constexpr int kLogFieldCount = 29;
/// Every field of LogRecord in memory order (kind, seq, tick, t, ..., reserved, checksum).
const std::array<LogField, kLogFieldCount>& log_fields();

/// Column names of the exported tick records: t_s first, then every other field but kind, reserved
/// and checksum in memory order, arrays as <name>_<joint index>, each with its unit as a suffix
/// (seq, tick, human_angle_0_rad, ..., torque_nm, latency_ns, ...).
std::vector<std::string> log_tick_columns();

/// Writes the tick records (RecordKind::kTick) as CSV: one header line (log_tick_columns()), one row
/// per tick, numbers with %.17g (doubles read back exactly). Returns the number of rows.
std::size_t write_log_csv(const Log& log, const std::string& path, io::Overwrite ow);

/// Writes the tick records as an OpenSim Storage file: header (the log's controller as name,
/// version=1, nRows, nColumns, inDegrees=no, endheader), then tab-separated columns with "time"
/// first (the remaining columns as log_tick_columns()). Returns the number of rows.
std::size_t write_log_sto(const Log& log, const std::string& path, io::Overwrite ow);

/// Writes the supervisor fault events (RecordKind::kFault) as CSV: t_s, seq, tick, kind (raised,
/// latched, ...), cause (bits), cause_names ('|'-separated), value. Returns the number of rows.
std::size_t write_log_events_csv(const Log& log, const std::string& path, io::Overwrite ow);

/// Number of records of a kind.
std::size_t count_records(const Log& log, RecordKind kind);

}  // namespace tandem::runtime
