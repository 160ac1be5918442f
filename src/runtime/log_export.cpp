#include "tandem/runtime/log_export.hpp"

#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <vector>

#include "tandem/core/supervisor.hpp"
#include "tandem/io/files.hpp"

namespace tandem::runtime {

namespace {

#define TANDEM_LOG_FIELD(name, unit, type, count) LogField{#name, unit, offsetof(LogRecord, name), type, count}

constexpr std::array<LogField, kLogFieldCount> kFields = {
    TANDEM_LOG_FIELD(kind, "", 'I', 1),
    TANDEM_LOG_FIELD(seq, "", 'I', 1),
    TANDEM_LOG_FIELD(tick, "", 'Q', 1),
    TANDEM_LOG_FIELD(t, "s", 'd', 1),
    TANDEM_LOG_FIELD(human_angle, "rad", 'd', kMaxHumanJoints),
    TANDEM_LOG_FIELD(human_velocity, "radps", 'd', kMaxHumanJoints),
    TANDEM_LOG_FIELD(human_accel, "radps2", 'd', kMaxHumanJoints),
    TANDEM_LOG_FIELD(thigh_angle, "rad", 'd', 1),
    TANDEM_LOG_FIELD(load_fz, "n", 'd', 1),
    TANDEM_LOG_FIELD(motor_angle, "rad", 'd', 1),
    TANDEM_LOG_FIELD(motor_velocity, "radps", 'd', 1),
    TANDEM_LOG_FIELD(estop, "", 'I', 1),
    TANDEM_LOG_FIELD(faults, "", 'I', 1),
    TANDEM_LOG_FIELD(torque, "nm", 'd', 1),
    TANDEM_LOG_FIELD(ref_angle, "rad", 'd', 1),
    TANDEM_LOG_FIELD(ref_velocity, "radps", 'd', 1),
    TANDEM_LOG_FIELD(raw_angle, "rad", 'd', 1),
    TANDEM_LOG_FIELD(raw_velocity, "radps", 'd', 1),
    TANDEM_LOG_FIELD(speed, "ms", 'd', 1),
    TANDEM_LOG_FIELD(period, "s", 'd', 1),
    TANDEM_LOG_FIELD(lag, "s", 'd', 1),
    TANDEM_LOG_FIELD(phase, "", 'i', 1),
    TANDEM_LOG_FIELD(heel_strike, "", 'I', 1),
    TANDEM_LOG_FIELD(latency_ns, "ns", 'q', 1),
    TANDEM_LOG_FIELD(finish_ns, "ns", 'q', 1),
    TANDEM_LOG_FIELD(supervisor_mode, "", 'I', 1),
    TANDEM_LOG_FIELD(active, "", 'I', 1),
    TANDEM_LOG_FIELD(reserved, "", 'I', 1),
    TANDEM_LOG_FIELD(checksum, "", 'I', 1),
};
#undef TANDEM_LOG_FIELD

constexpr std::size_t type_size(char t) { return t == 'd' || t == 'Q' || t == 'q' ? 8 : 4; }

// The table covers the record exactly: fields in order, back to back, ending at its size.
constexpr bool covers_record() {
  std::size_t at = 0;
  for (const LogField& f : kFields) {
    if (f.offset != at) return false;
    at += type_size(f.type) * static_cast<std::size_t>(f.count);
  }
  return at == sizeof(LogRecord);
}
static_assert(covers_record(), "log_fields() must list every LogRecord field in order");

bool exported(const LogField& f) {
  return std::strcmp(f.name, "kind") != 0 && std::strcmp(f.name, "reserved") != 0 && std::strcmp(f.name, "checksum") != 0;
}

/// The exported fields in table order: the time t first (a Storage file's first column is its time),
/// then the others in memory order.
std::vector<const LogField*> table_fields() {
  std::vector<const LogField*> out;
  for (const LogField& f : kFields)
    if (std::strcmp(f.name, "t") == 0) out.push_back(&f);
  for (const LogField& f : kFields)
    if (exported(f) && std::strcmp(f.name, "t") != 0) out.push_back(&f);
  return out;
}

std::string column_name(const LogField& f, int j) {
  std::string n = f.name;
  if (f.count > 1) {
    n += '_';
    n += std::to_string(j);
  }
  // the unit as a suffix, unless the field's name already ends with it (latency_ns, finish_ns)
  const std::string suffix = std::string("_") + f.unit;
  if (f.unit[0] && !(n.size() > suffix.size() && n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0))
    n += suffix;
  return n;
}

void put_value(std::string& out, const LogRecord& r, const LogField& f, int j) {
  const unsigned char* p = reinterpret_cast<const unsigned char*>(&r) + f.offset + type_size(f.type) * static_cast<std::size_t>(j);
  char buf[40];
  switch (f.type) {
    case 'd': {
      double v;
      std::memcpy(&v, p, 8);
      std::snprintf(buf, sizeof buf, "%.17g", v);
      break;
    }
    case 'I': {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      std::snprintf(buf, sizeof buf, "%" PRIu32, v);
      break;
    }
    case 'i': {
      std::int32_t v;
      std::memcpy(&v, p, 4);
      std::snprintf(buf, sizeof buf, "%" PRId32, v);
      break;
    }
    case 'Q': {
      std::uint64_t v;
      std::memcpy(&v, p, 8);
      std::snprintf(buf, sizeof buf, "%" PRIu64, v);
      break;
    }
    default: {
      std::int64_t v;
      std::memcpy(&v, p, 8);
      std::snprintf(buf, sizeof buf, "%" PRId64, v);
      break;
    }
  }
  out += buf;
}

std::size_t write_ticks(const Log& log, const std::string& path, io::Overwrite ow, char sep, const std::string& header,
                        const std::string& time_name) {
  std::string text;
  std::string line = header;
  bool first = true;
  const std::vector<const LogField*> fields = table_fields();
  for (const LogField* fd : fields) {
    for (int j = 0; j < fd->count; ++j) {
      if (!first) line += sep;
      line += first && !time_name.empty() ? time_name : column_name(*fd, j);
      first = false;
    }
  }
  line += '\n';
  text += line;
  std::size_t rows = 0;
  for (const LogRecord& r : log.records) {
    if (r.kind != static_cast<std::uint32_t>(RecordKind::kTick)) continue;
    line.clear();
    first = true;
    for (const LogField* fd : fields) {
      for (int j = 0; j < fd->count; ++j) {
        if (!first) line += sep;
        put_value(line, r, *fd, j);
        first = false;
      }
    }
    line += '\n';
    text += line;
    ++rows;
  }
  io::write_file_atomic(path, text, ow);
  return rows;
}

}  // namespace

const std::array<LogField, kLogFieldCount>& log_fields() { return kFields; }

std::vector<std::string> log_tick_columns() {
  std::vector<std::string> out;
  for (const LogField* f : table_fields())
    for (int j = 0; j < f->count; ++j) out.push_back(column_name(*f, j));
  return out;
}

std::size_t count_records(const Log& log, RecordKind kind) {
  std::size_t n = 0;
  for (const LogRecord& r : log.records) n += r.kind == static_cast<std::uint32_t>(kind);
  return n;
}

std::size_t write_log_csv(const Log& log, const std::string& path, io::Overwrite ow) {
  return write_ticks(log, path, ow, ',', "", "");
}

std::size_t write_log_sto(const Log& log, const std::string& path, io::Overwrite ow) {
  // The columns are "time" (the t_s column), then seq, tick, ...; OpenSim counts the time column.
  const std::size_t columns = log_tick_columns().size();
  const std::string name = log.header.controller[0] ? log.header.controller : "tandem_log";
  const std::string header = name + "\nversion=1\nnRows=" + std::to_string(count_records(log, RecordKind::kTick)) +
                             "\nnColumns=" + std::to_string(columns) + "\ninDegrees=no\nendheader\n";
  // log_tick_columns()[0] is t_s: the Storage format names its time column "time"
  return write_ticks(log, path, ow, '\t', header, "time");
}

std::size_t write_log_events_csv(const Log& log, const std::string& path, io::Overwrite ow) {
  std::string text = "t_s,seq,tick,kind,cause,cause_names,value\n";
  std::size_t rows = 0;
  char buf[64];
  for (const LogRecord& r : log.records) {
    if (r.kind != static_cast<std::uint32_t>(RecordKind::kFault)) continue;
    std::string line;
    std::snprintf(buf, sizeof buf, "%.17g,", r.t);
    line += buf;
    line += std::to_string(r.seq);
    line += ',';
    line += std::to_string(r.tick);
    line += ',';
    line += r.phase >= 0 && r.phase <= static_cast<std::int32_t>(FaultLogKind::kThermal)
                ? to_string(static_cast<FaultLogKind>(r.phase))
                : "unknown";
    line += ',';
    line += std::to_string(r.faults);
    line += ',';
    bool first = true;
    for (int b = 0; b < 32; ++b)
      if (r.faults & (1u << b)) {
        if (!first) line += '|';
        line += fault_name(1u << b);
        first = false;
      }
    std::snprintf(buf, sizeof buf, ",%.17g\n", r.torque);
    line += buf;
    text += line;
    ++rows;
  }
  io::write_file_atomic(path, text, ow);
  return rows;
}

}  // namespace tandem::runtime
