// Gait and signal tools (tandem::fit, fit/gait.hpp and fit/signal.hpp) and the metrics of both
// papers (tandem::eval, eval/metrics.hpp) on numpy arrays.
#include "bindings.hpp"
#include "tandem/eval/metrics.hpp"
#include "tandem/fit/gait.hpp"
#include "tandem/fit/signal.hpp"

namespace tandem::python {
namespace {

/// The contact thresholds of detect_contacts() and events_from_grf(), from their keyword arguments.
fit::ContactParams contact_params(double on_n, double off_n, double min_contact_s, double min_swing_s, double smooth_hz) {
  fit::ContactParams p;
  p.on_n = on_n;
  p.off_n = off_n;
  p.min_contact_s = min_contact_s;
  p.min_swing_s = min_swing_s;
  p.smooth_hz = smooth_hz;
  return p;
}

}  // namespace

void bind_gait(py::module_& m) {
  m.def("interpolate", &fit::interpolate, py::arg("t"), py::arg("x"), py::arg("tq"),
        "Linear interpolation of (t, x) at tq (every tq inside [t[0], t[-1]]).");
  m.def("uniform_grid", &fit::uniform_grid, py::arg("t0"), py::arg("t1"), py::arg("rate"));
  m.def("is_uniform", &fit::is_uniform, py::arg("t"), py::arg("rel_tol") = 1e-3);
  m.def("lowpass", &fit::lowpass, py::arg("x"), py::arg("sample_rate_hz"), py::arg("cutoff_hz"),
        "Zero-phase 2nd-order Butterworth run forwards and backwards (gain 0.5 at cutoff_hz, no phase shift).");
  m.def(
      "resample",
      [](const io::Trial& t, double rate_hz, bool antialias) {
        fit::ResampleOptions o;
        o.rate_hz = rate_hz;
        o.antialias = antialias;
        return fit::resample(t, o);
      },
      py::arg("trial"), py::arg("rate_hz") = 100.0, py::arg("antialias") = true,
      "The trial's channels on a uniform grid (antialias: low-pass at 0.4 x rate_hz when downsampling).");
  m.def("angular_velocity", &fit::angular_velocity, py::arg("t"), py::arg("angle"), py::arg("cutoff_hz") = 0.0,
        "d(angle)/dt: optional zero-phase low-pass (0: none), then central differences.");
  m.def("add_velocities", &fit::add_velocities, py::arg("trial"), py::arg("cutoff_hz") = 0.0,
        "Adds a velocity channel for every angle channel without one (in place); returns how many.");
  m.def("derivative", &fit::derivative, py::arg("t"), py::arg("x"), "Central differences, one-sided at the ends.");
  m.def("rmse", &fit::rmse, py::arg("a"), py::arg("b"));
  m.def("correlation", &fit::correlation, py::arg("a"), py::arg("b"), "Pearson r.");

  m.def(
      "detect_contacts",
      [](const Eigen::VectorXd& t, const Eigen::VectorXd& fz, const std::string& side, double on_n, double off_n,
         double min_contact_s, double min_swing_s, double smooth_hz) {
        return fit::detect_contacts(t, fz, parse_side(side), contact_params(on_n, off_n, min_contact_s, min_swing_s, smooth_hz));
      },
      py::arg("t"), py::arg("fz"), py::arg("side"), py::arg("on_n") = 150.0, py::arg("off_n") = 30.0,
      py::arg("min_contact_s") = 0.1, py::arg("min_swing_s") = 0.1, py::arg("smooth_hz") = 0.0,
      "Foot Strike / Foot Off events of one side from its vertical GRF (N) with hysteresis.");
  m.def(
      "events_from_grf",
      [](const io::Trial& t, double on_n, double off_n, double min_contact_s, double min_swing_s, double smooth_hz) {
        return fit::events_from_grf(t, contact_params(on_n, off_n, min_contact_s, min_swing_s, smooth_hz));
      },
      py::arg("trial"), py::arg("on_n") = 150.0, py::arg("off_n") = 30.0, py::arg("min_contact_s") = 0.1,
      py::arg("min_swing_s") = 0.1, py::arg("smooth_hz") = 0.0, "Both sides' events from the trial's grf channels.");

  py::class_<fit::GaitCycle>(m, "GaitCycle", "Heel strike to the next heel strike of the same side.")
      .def(py::init([](const std::string& side, double start, double end, double toe_off) {
             return fit::GaitCycle{parse_side(side), start, end, toe_off};
           }),
           py::arg("side"), py::arg("start"), py::arg("end"), py::arg("toe_off") = -1.0)
      .def_property_readonly("side", [](const fit::GaitCycle& c) { return std::string(io::to_string(c.side)); })
      .def_readonly("start", &fit::GaitCycle::start, "s")
      .def_readonly("end", &fit::GaitCycle::end, "s")
      .def_readonly("toe_off", &fit::GaitCycle::toe_off, "s, < 0 if none")
      .def_property_readonly("duration", &fit::GaitCycle::duration)
      .def_property_readonly("stance", &fit::GaitCycle::stance, "stance fraction 0..1, -1 without a toe off")
      .def("__repr__", [](const fit::GaitCycle& c) {
        return "GaitCycle(side='" + std::string(io::to_string(c.side)) + "', start=" + std::to_string(c.start) +
               ", end=" + std::to_string(c.end) + ", toe_off=" + std::to_string(c.toe_off) + ")";
      });
  m.def(
      "gait_cycles",
      [](const std::vector<io::Event>& events, const std::string& side, double min_s, double max_s,
         bool require_toe_off, py::object rejected) {
        fit::CycleLimits lim;
        lim.min_s = min_s;
        lim.max_s = max_s;
        lim.require_toe_off = require_toe_off;
        std::vector<std::string> rej;
        auto c = fit::gait_cycles(events, parse_side(side), lim, &rej);
        if (!rejected.is_none())
          for (const auto& r : rej) rejected.attr("append")(r);
        return c;
      },
      py::arg("events"), py::arg("side"), py::arg("min_s") = 0.4, py::arg("max_s") = 3.0,
      py::arg("require_toe_off") = true, py::arg("rejected") = py::none(),
      "Gait cycles of one side from Foot Strike / Foot Off events; refused candidates are described in `rejected` "
      "(a list to append to), never dropped silently.");
  m.def("normalise_cycle", &fit::normalise_cycle, py::arg("t"), py::arg("x"), py::arg("cycle"), py::arg("n") = 101);
  m.def("normalise_cycles", &fit::normalise_cycles, py::arg("t"), py::arg("x"), py::arg("cycles"), py::arg("n") = 101,
        "One row per cycle, n points 0..100 %.");
  m.def("thigh_inclination", &fit::thigh_inclination, py::arg("hip_joint"), py::arg("pelvis_tilt"),
        "thigh = hip + pelvis_tilt (pelvis tilt posterior positive).");
  m.def("hip_joint_from_thigh", &fit::hip_joint_from_thigh, py::arg("thigh"), py::arg("pelvis_tilt"));
  m.def(
      "add_thigh_inclination",
      [](io::Trial& t, const std::string& side) { fit::add_thigh_inclination(t, parse_side(side)); }, py::arg("trial"),
      py::arg("side"), "Adds the thigh angle channel of a side from its hip angle and the pelvis tilt (in place).");

  m.def(
      "tracking_error",
      [](const Eigen::VectorXd& estimate, const Eigen::VectorXd& measured) {
        const eval::TrackingError e = eval::tracking_error(estimate, measured);
        return py::dict(py::arg("rmse") = e.rmse, py::arg("correlation") = e.correlation, py::arg("max_abs") = e.max_abs);
      },
      py::arg("estimate"), py::arg("measured"), "RMSE, Pearson r and largest absolute error.");
}

}  // namespace tandem::python
