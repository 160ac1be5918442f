// The closed-loop simulation job of `tandem sim` (runtime::run_sim_job, runtime/sim_job.hpp) from
// Python: the same function, options and messages as the command line; the result is the dict of
// SimJobResult::to_json (what `tandem sim --json` prints).
#include <string>
#include <vector>

#include "bindings.hpp"
#include "tandem/runtime/sim_job.hpp"

namespace tandem::python {
namespace {

py::object simulate(const std::string& controller, const std::string& params, const std::string& scenario,
                    const std::vector<std::string>& faults, int level, std::uint64_t seed, double rate_hz,
                    double body_mass, const std::string& prosthetic_side, const std::string& out, bool force,
                    const std::string& supervisor, const std::string& data_root, const std::string& command) {
  runtime::SimJob job;
  job.controller = controller;
  job.params = params;
  job.scenario = scenario;
  job.faults = faults;
  job.level = level;
  job.seed = seed;
  job.rate_hz = rate_hz;
  job.body_mass = body_mass;
  job.prosthetic_side = prosthetic_side;
  job.out = out;
  job.force = force;
  job.supervisor = supervisor;
  job.data_root = data_root;
  job.command = command;
  return run_job_to_python([&] { return runtime::run_sim_job(job); });
}

}  // namespace

void bind_sim(py::module_& m) {
  m.def("_simulate", &simulate, py::arg("controller"), py::arg("params"), py::arg("scenario"), py::arg("faults"),
        py::arg("level"), py::arg("seed"), py::arg("rate_hz"), py::arg("body_mass"), py::arg("prosthetic_side"),
        py::arg("out"), py::arg("force"), py::arg("supervisor"), py::arg("data_root"), py::arg("command"));
  m.def("_level2_available", &runtime::level2_available,
        "Whether this module runs level-2 simulations (the MuJoCo walker).");
}

}  // namespace tandem::python
