// tandem._tandem: the compiled part of the Python package `tandem` (python/tandem/__init__.py wraps
// and re-exports it). Exceptions, fault and mode names, and the registration of every part.
#include <optional>
#include <stdexcept>

#include "bindings.hpp"
#include "tandem/core/supervisor.hpp"
#include "tandem/core/types.hpp"
#include "tandem/io/errors.hpp"

namespace tandem::python {

io::Side parse_side(const std::string& s) {
  if (const std::optional<io::Side> d = io::parse_side(s)) return *d;
  if (s == "none" || s.empty()) return io::Side::kNone;
  throw std::invalid_argument("side: expected " + std::string(io::kSideSpellings) + ", or none, got \"" + s + "\"");
}

char side_letter(const std::string& s) {
  const io::Side d = parse_side(s);
  if (d == io::Side::kNone)
    throw std::invalid_argument("side: expected " + std::string(io::kSideSpellings) + ", got \"" + s + "\"");
  return d == io::Side::kLeft ? 'L' : 'R';
}

io::Joint parse_joint(const std::string& s) {
  for (io::Joint j : {io::Joint::kHip, io::Joint::kKnee, io::Joint::kAnkle, io::Joint::kPelvisTilt, io::Joint::kThigh,
                      io::Joint::kGrf})
    if (s == io::to_string(j)) return j;
  throw std::invalid_argument("joint: expected hip, knee, ankle, pelvis_tilt, thigh or grf, got \"" + s + "\"");
}

io::Quantity parse_quantity(const std::string& s) {
  for (io::Quantity q : {io::Quantity::kAngle, io::Quantity::kVelocity, io::Quantity::kForce})
    if (s == io::to_string(q)) return q;
  throw std::invalid_argument("quantity: expected angle, velocity or force, got \"" + s + "\"");
}

const char* unit_of(io::Quantity q) {
  return q == io::Quantity::kAngle ? "rad" : q == io::Quantity::kVelocity ? "rad/s" : "N";
}

void bind_core(py::module_& m) {
  m.attr("FAULT_BIT_COUNT") = kFaultBitCount;
  m.def(
      "fault_bits",
      [] {
        py::list out;
        for (int b = 0; b < kFaultBitCount; ++b) out.append(py::make_tuple(fault_name(1u << b), 1u << b));
        return out;
      },
      "Every fault bit as (name, value), lowest first (the names of tandem/core/types.hpp: logs, parameter files).");
  m.def("fault_name", &fault_name, py::arg("bit"), "Name of one fault bit (\"unknown\" for anything else).");
  m.def(
      "supervisor_modes",
      [] {
        py::list out;
        for (int k = 0; k <= static_cast<int>(SupervisorMode::kEstop); ++k)
          out.append(py::make_tuple(to_string(static_cast<SupervisorMode>(k)), k));
        return out;
      },
      "Every supervisor mode as (name, value).");
  m.def(
      "fault_log_kinds",
      [] {
        py::list out;
        for (int k = 0; k <= static_cast<int>(FaultLogKind::kThermal); ++k)
          out.append(py::make_tuple(to_string(static_cast<FaultLogKind>(k)), k));
        return out;
      },
      "Every kind of supervisor fault-log entry as (name, value).");
}

}  // namespace tandem::python

PYBIND11_MODULE(_tandem, m) {
  using namespace tandem::python;
  m.doc() = "tandem: coordination-based control of powered knee prostheses (compiled part; use `import tandem`).";
  m.attr("__version__") = TANDEM_VERSION;
  // tandem.Error, and the two file errors of the C++ library under it.
  static py::exception<std::runtime_error> error(m, "Error", PyExc_Exception);
  error.doc() = "Base of the errors of tandem's files (the message names the file, the place and the problem).";
  py::register_exception<tandem::io::DataError>(m, "DataError", error.ptr());
  py::register_exception<tandem::io::ParamError>(m, "ParamError", error.ptr());
  m.attr("DataError").attr("__doc__") = "A data file (trial, log, run) could not be used: file, place (line, byte offset) and problem.";
  m.attr("ParamError").attr("__doc__") = "A parameter file could not be used: file, field and problem.";
  bind_core(m);
  bind_controller(m);
  bind_readers(m);
  bind_gait(m);
  bind_training(m);
  bind_replay(m);
  bind_log(m);
  bind_sim(m);
}
