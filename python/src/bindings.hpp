// The Python module tandem._tandem (docs/python.md): pybind11 bindings of tandem's libraries. One
// file per area; each registers its part of the module. The module calls the library functions the
// command-line program calls (no second implementation): io readers, io::load_controller through the
// replay and runtime loaders, eval::replay, the training pipelines, the benchmark, the run log, the
// simulation job (runtime::run_sim_job).
// Errors: io::DataError -> tandem.DataError, io::ParamError -> tandem.ParamError (both subclasses of
// tandem.Error), std::invalid_argument -> ValueError; the message is the C++ one unchanged.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>
#include <string>
#include <vector>

#include "tandem/io/markers.hpp"
#include "tandem/io/trial.hpp"

namespace py = pybind11;

namespace tandem::python {

void bind_core(py::module_& m);
void bind_controller(py::module_& m);
void bind_readers(py::module_& m);
void bind_gait(py::module_& m);
void bind_training(py::module_& m);
void bind_replay(py::module_& m);
void bind_log(py::module_& m);
void bind_sim(py::module_& m);

// ---- names of the trial enums, as in column maps ("hip", "left", "angle") ------------------------

io::Side parse_side(const std::string& s);        ///< left | right | none (also l, r, L, R)
io::Joint parse_joint(const std::string& s);      ///< hip | knee | ankle | pelvis_tilt | thigh | grf
io::Quantity parse_quantity(const std::string& s);  ///< angle | velocity | force
char side_letter(const std::string& s);           ///< 'L' or 'R' (left, right, l, r, L, R)
const char* unit_of(io::Quantity q);              ///< rad, rad/s, N

/// A marker set as the jobs take it, the names the command line gives (--leg-markers,
/// --side-prefixes, --pelvis-markers); nullopt: all empty (the ISB defaults). ValueError naming
/// `where` for a set without two anterior and two posterior pelvis markers.
/// Python objects from JSON text (json.loads): a job's result as the dict its command's --json prints.
py::object json_to_python(const std::string& text);

/// Runs a job (`run` returns a result with to_json()) without the GIL, since a job touches no
/// Python object, and returns json_to_python of its JSON.
template <typename Run>
py::object run_job_to_python(Run&& run) {
  std::string text;
  {
    py::gil_scoped_release nogil;
    text = run().to_json().dump();
  }
  return json_to_python(text);
}

void marker_names(const std::optional<io::SagittalMarkerSet>& markers, const std::string& where,
                  std::vector<std::string>& leg, std::vector<std::string>& prefixes, std::vector<std::string>& pelvis,
                  double& max_gap_s);

}  // namespace tandem::python
