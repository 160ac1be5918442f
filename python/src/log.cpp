// Run logs (runtime/log.hpp) as numpy structured arrays, and their export (runtime/log_export.hpp).
#include <cstring>

#include "bindings.hpp"
#include "tandem/io/files.hpp"
#include "tandem/runtime/log.hpp"
#include "tandem/runtime/log_export.hpp"

namespace tandem::python {
namespace {

const char* numpy_type(char t) {
  switch (t) {
    case 'd': return "<f8";
    case 'I': return "<u4";
    case 'i': return "<i4";
    case 'Q': return "<u8";
    default: return "<i8";
  }
}

/// The numpy dtype of LogRecord from runtime::log_fields() (offsets and itemsize as in memory).
py::dtype record_dtype() {
  py::list names, formats, offsets;
  for (const runtime::LogField& f : runtime::log_fields()) {
    names.append(f.name);
    formats.append(f.count > 1 ? py::str(std::to_string(f.count) + numpy_type(f.type)) : py::str(numpy_type(f.type)));
    offsets.append(f.offset);
  }
  py::dict spec;
  spec["names"] = names;
  spec["formats"] = formats;
  spec["offsets"] = offsets;
  spec["itemsize"] = sizeof(runtime::LogRecord);
  return py::dtype::from_args(spec);
}

py::dict header_dict(const runtime::LogHeader& h) {
  py::dict d;
  d["version"] = h.version;
  d["rate_hz"] = h.rate_hz;
  d["record_count"] = h.record_count;
  d["dropped"] = h.dropped;
  d["virtual_clock"] = (h.flags & runtime::kLogFlagVirtualClock) != 0;
  d["controller"] = std::string(h.controller);
  d["backend"] = std::string(h.backend);
  d["params_hash"] = std::string(h.params_hash);
  d["params_path"] = std::string(h.params_path);
  return d;
}

}  // namespace

void bind_log(py::module_& m) {
  m.def("log_record_dtype", &record_dtype, "numpy dtype of one log record (312 bytes, the fields of LogRecord).");
  m.def(
      "_read_log",
      [](const std::string& path) {
        const runtime::Log log = runtime::read_log(path);
        py::array records(record_dtype(), std::vector<py::ssize_t>{static_cast<py::ssize_t>(log.records.size())});
        if (!log.records.empty())
          std::memcpy(records.mutable_data(), log.records.data(), log.records.size() * sizeof(runtime::LogRecord));
        return py::make_tuple(header_dict(log.header), records);
      },
      py::arg("path"));
  m.def(
      "export_log",
      [](const std::string& path, const std::string& csv, const std::string& sto, const std::string& events,
         bool force) {
        if (csv.empty() && sto.empty() && events.empty())
          throw std::invalid_argument("export_log: give csv, sto and/or events");
        const io::Overwrite ow = force ? io::Overwrite::kReplace : io::Overwrite::kRefuse;
        for (const std::string* out : {&csv, &sto, &events})
          if (!out->empty()) {
            io::refuse_same_file(*out, {{"log", path}});
            io::check_output_free(*out, ow);
          }
        const runtime::Log log = runtime::read_log(path);
        py::dict d;
        if (!csv.empty()) d["csv"] = runtime::write_log_csv(log, csv, ow);
        if (!sto.empty()) d["sto"] = runtime::write_log_sto(log, sto, ow);
        if (!events.empty()) d["events"] = runtime::write_log_events_csv(log, events, ow);
        return d;
      },
      py::arg("path"), py::kw_only(), py::arg("csv") = "", py::arg("sto") = "", py::arg("events") = "",
      py::arg("force") = false,
      "Writes a log's tick records as CSV and/or OpenSim .sto and its fault events as CSV (as `tandem log export`); "
      "an existing output is an error unless force=True. Returns the rows written per file.");
  m.def("log_tick_columns", &runtime::log_tick_columns, "Column names of the exported tick records.");
  m.def(
      "_write_log",
      [](const std::string& path, double rate_hz, const std::string& controller, py::array records) {
        // For tests and tools: a log from a structured array of log_record_dtype() (checksums recomputed).
        if (!records.dtype().equal(record_dtype()))
          throw std::invalid_argument("records: expected an array of tandem.log_record_dtype()");
        const std::size_t n = static_cast<std::size_t>(records.size());
        std::vector<runtime::LogRecord> v(n);
        py::array c = py::array::ensure(records, py::array::c_style);
        if (n) std::memcpy(v.data(), c.data(), n * sizeof(runtime::LogRecord));
        runtime::write_log(path, runtime::make_header(rate_hz, true, controller, "python", "", ""), v);
      },
      py::arg("path"), py::arg("rate_hz"), py::arg("controller"), py::arg("records"));
}

}  // namespace tandem::python
