// Controllers from Python: any parameter file (io::load_controller's dispatch on "method", through
// the replay loader for a bare controller and the runtime's controller stack for a supervised one),
// stepped one sample at a time (step) or over numpy arrays (step_many) through the same step() the
// device runs.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <new>
#include <optional>
#include <stdexcept>
#include <string>

#include "bindings.hpp"
#include "tandem/core/controller.hpp"
#include "tandem/core/supervised_controller.hpp"
#include "tandem/eval/replay.hpp"
#include "tandem/io/params.hpp"
#include "tandem/runtime/runner.hpp"

namespace tandem::python {
namespace {

/// A controller as Python sees it: bare (what `tandem replay` runs) or behind its supervisor (what
/// `tandem run` and the C ABI run).
class PyController {
 public:
  /// rate: the supervisor's control rate (None: the parameter file's control_rate), checked by the
  /// runtime against the file's declared rates. A bare controller runs at whatever rate its samples
  /// come (as in replay); its rate_hz is the file's control_rate, for information.
  static std::unique_ptr<PyController> load(const std::string& path, bool supervised, const std::string& supervisor,
                                            std::optional<double> rate) {
    auto c = std::make_unique<PyController>();
    const io::ParamInfo header = io::read_param_info(path);
    const double rate_hz = rate ? *rate : header.control_rate;
    c->rate_hz_ = rate_hz;
    if (supervised) {
      c->stack_ = runtime::make_controller_stack(path, rate_hz, supervisor);
      c->ctl_ = &c->stack_->supervised;
      c->info_ = c->stack_->info;
      c->ratio_ = c->stack_->transmission_ratio;
      c->supervisor_path_ = supervisor.empty() ? "" : supervisor;
    } else {
      eval::ReplayController<double> rc = eval::load_replay_controller<double>(path);
      c->bare_ = std::move(rc.controller);
      c->ctl_ = c->bare_.get();
      c->info_ = rc.info;
      c->ratio_ = rc.transmission_ratio;
    }
    c->ctl_->reset();
    return c;
  }

  bool supervised() const { return stack_ != nullptr; }
  Controller<double>& ctl() { return *ctl_; }
  const Controller<double>& ctl() const { return *ctl_; }
  SupervisedController<double>& sup() {
    if (!stack_) throw std::logic_error("this controller has no supervisor (load_controller(..., supervisor=...))");
    return stack_->supervised;
  }
  const SupervisedController<double>& sup() const { return const_cast<PyController*>(this)->sup(); }
  const io::ParamInfo& info() const { return info_; }
  double ratio() const { return ratio_; }
  double rate_hz() const { return rate_hz_; }
  const runtime::ControllerStack* stack() const { return stack_.get(); }
  std::uint32_t next_seq = 0;

  void reset() {
    ctl_->reset();
    next_seq = 0;
  }

 private:
  std::unique_ptr<Controller<double>> bare_;
  std::unique_ptr<runtime::ControllerStack> stack_;
  Controller<double>* ctl_ = nullptr;
  io::ParamInfo info_;
  double ratio_ = 1;
  double rate_hz_ = 0;
  std::string supervisor_path_;
};

/// One step's output (Command<double>) with the supervisor's mode after the step.
struct PyCommand {
  Command<double> c;
  int mode = -1;    ///< SupervisorMode, -1 without a supervisor
  int active = 0;   ///< index of the active controller of the fallback chain
};

/// Up to kMaxHumanJoints numbers from None, a number, a sequence or a 1-D array.
int fill_joints(py::handle h, double* dst, const char* name) {
  if (h.is_none()) return 0;
  if (PyFloat_Check(h.ptr()) || PyLong_Check(h.ptr())) {
    dst[0] = PyFloat_AsDouble(h.ptr());
    return 1;
  }
  PyObject* seq = PySequence_Fast(h.ptr(), name);
  if (!seq) throw py::error_already_set();
  const Py_ssize_t n = PySequence_Fast_GET_SIZE(seq);
  if (n > kMaxHumanJoints) {
    Py_DECREF(seq);
    throw std::invalid_argument(std::string(name) + ": at most " + std::to_string(kMaxHumanJoints) + " joints, got " +
                                std::to_string(n));
  }
  PyObject** items = PySequence_Fast_ITEMS(seq);
  for (Py_ssize_t j = 0; j < n; ++j) {
    const double v = PyFloat_AsDouble(items[j]);
    if (v == -1.0 && PyErr_Occurred()) {
      Py_DECREF(seq);
      throw py::error_already_set();
    }
    dst[j] = v;
  }
  Py_DECREF(seq);
  return static_cast<int>(n);
}

double number(py::handle h, const char* name) {
  const double v = PyFloat_AsDouble(h.ptr());
  if (v == -1.0 && PyErr_Occurred()) {
    PyErr_Clear();
    throw std::invalid_argument(std::string(name) + ": expected a number");
  }
  return v;
}

PyCommand step_one(PyController& c, double t, py::handle seq, py::handle human_angle, py::handle human_velocity,
                   py::handle human_accel, double thigh_angle, double load_fz, py::handle motor_angle,
                   py::handle motor_velocity, py::handle knee_angle, py::handle knee_velocity, bool estop) {
  Sample<double> s;
  s.t = t;
  if (seq.is_none()) {
    s.seq = c.next_seq;
  } else {
    const long long q = PyLong_AsLongLong(seq.ptr());
    if (q == -1 && PyErr_Occurred()) throw py::error_already_set();
    if (q < 0 || q > 0xFFFFFFFFLL) throw std::invalid_argument("seq: expected 0 .. 2**32-1");
    s.seq = static_cast<std::uint32_t>(q);
  }
  fill_joints(human_angle, s.human_angle, "human_angle");
  fill_joints(human_velocity, s.human_velocity, "human_velocity");
  fill_joints(human_accel, s.human_accel, "human_accel");
  s.thigh_angle = thigh_angle;
  s.load_fz = load_fz;
  if (!motor_angle.is_none() && !knee_angle.is_none())
    throw std::invalid_argument("give motor_angle (motor side) or knee_angle (joint side), not both");
  if (!motor_velocity.is_none() && !knee_velocity.is_none())
    throw std::invalid_argument("give motor_velocity (motor side) or knee_velocity (joint side), not both");
  if (!motor_angle.is_none()) s.motor_angle = number(motor_angle, "motor_angle");
  if (!knee_angle.is_none()) s.motor_angle = number(knee_angle, "knee_angle") * c.ratio();
  if (!motor_velocity.is_none()) s.motor_velocity = number(motor_velocity, "motor_velocity");
  if (!knee_velocity.is_none()) s.motor_velocity = number(knee_velocity, "knee_velocity") * c.ratio();
  s.estop = estop;
  PyCommand out;
  out.c = c.ctl().step(s);
  c.next_seq = s.seq + 1;
  if (c.supervised()) {
    out.mode = static_cast<int>(c.sup().supervisor().mode);
    out.active = c.sup().active();
  }
  return out;
}

// step() and step_many() as CPython METH_FASTCALL | METH_KEYWORDS methods. pybind11's dispatcher
// looks every keyword parameter up in a kwargs dict built per call (a new string per name), about
// 0.2 us per keyword; these entries match the call's keyword names against interned names (pointer
// compare first), with the same parameters, defaults and errors as a Python function (TypeError for
// the call's shape, ValueError for values). Both take the same fields in the same order.
constexpr int kStepArgs = 12;
constexpr const char* kStepArgNames[kStepArgs] = {"t",         "seq",          "human_angle",    "human_velocity",
                                                   "human_accel", "thigh_angle", "load_fz",        "motor_angle",
                                                   "motor_velocity", "knee_angle", "knee_velocity", "estop"};

int step_arg_index(PyObject* name) {
  static PyObject* interned[kStepArgs] = {};
  if (!interned[0])
    for (int i = 0; i < kStepArgs; ++i) interned[i] = PyUnicode_InternFromString(kStepArgNames[i]);  // kept for good
  for (int i = 0; i < kStepArgs; ++i)
    if (interned[i] == name) return i;
  for (int i = 0; i < kStepArgs; ++i)
    if (PyUnicode_Compare(interned[i], name) == 0) return i;
  return -1;
}

/// The call's arguments into v (nullptr where not given): t by position or name, the others by name
/// only. False with a TypeError set when the call does not fit `fn(t, *, seq=..., ...)`.
bool parse_step_args(const char* fn, PyObject* const* args, Py_ssize_t nargs, PyObject* kwnames,
                     PyObject* (&v)[kStepArgs]) {
  if (nargs > 1) {
    PyErr_Format(PyExc_TypeError, "%s() takes 1 positional argument (t) but %zd were given", fn, nargs);
    return false;
  }
  if (nargs == 1) v[0] = args[0];
  const Py_ssize_t nk = kwnames ? PyTuple_GET_SIZE(kwnames) : 0;
  for (Py_ssize_t k = 0; k < nk; ++k) {
    PyObject* name = PyTuple_GET_ITEM(kwnames, k);
    const int i = step_arg_index(name);
    if (i < 0) {
      PyErr_Format(PyExc_TypeError, "%s() got an unexpected keyword argument '%U'", fn, name);
      return false;
    }
    if (v[i]) {
      PyErr_Format(PyExc_TypeError, "%s() got multiple values for argument '%U'", fn, name);
      return false;
    }
    v[i] = args[nargs + k];
  }
  if (!v[0]) {
    PyErr_Format(PyExc_TypeError, "%s() missing required argument 't'", fn);
    return false;
  }
  return true;
}

/// Runs fn() and turns a C++ exception into the Python exception pybind11 would raise for it
/// (nullptr returned with the error set).
template <typename Fn>
PyObject* guarded(Fn&& fn) {
  try {
    return fn();
  } catch (py::error_already_set& e) {
    e.restore();
  } catch (const py::builtin_exception& e) {
    e.set_error();
  } catch (const std::invalid_argument& e) {
    PyErr_SetString(PyExc_ValueError, e.what());
  } catch (const std::bad_alloc&) {
    PyErr_NoMemory();
  } catch (const std::exception& e) {
    PyErr_SetString(PyExc_RuntimeError, e.what());
  }
  return nullptr;
}

/// The Controller behind `self` (a method's first argument). pybind11's cast looks the C++ type up
/// by name on every call; its type record is looked up once here.
PyController& self_controller(PyObject* self) {
  static const py::detail::type_info* const info = py::detail::get_type_info(typeid(PyController));
  py::detail::type_caster_generic caster(info);
  if (!caster.load(self, false) || !caster.value) throw py::type_error("expected a tandem.Controller");
  return *static_cast<PyController*>(caster.value);
}

double step_number(PyObject* o, const char* name) {
  const double v = PyFloat_AsDouble(o);
  if (v == -1.0 && PyErr_Occurred()) {
    PyErr_Clear();
    throw py::type_error(std::string("step(): ") + name + ": expected a number");
  }
  return v;
}

PyObject* step_fastcall(PyObject* self, PyObject* const* args, Py_ssize_t nargs, PyObject* kwnames) {
  PyObject* v[kStepArgs] = {};
  if (!parse_step_args("step", args, nargs, kwnames, v)) return nullptr;
  return guarded([&]() -> PyObject* {
    PyController& c = self_controller(self);
    const auto h = [&](int i) { return py::handle(v[i] ? v[i] : Py_None); };
    bool estop = false;
    if (v[11]) {
      const int b = PyObject_IsTrue(v[11]);
      if (b < 0) throw py::error_already_set();
      estop = b != 0;
    }
    PyCommand out = step_one(c, step_number(v[0], "t"), h(1), h(2), h(3), h(4), v[5] ? step_number(v[5], "thigh_angle") : 0.0,
                             v[6] ? step_number(v[6], "load_fz") : 0.0, h(7), h(8), h(9), h(10), estop);
    return py::cast(std::move(out)).release().ptr();
  });
}

// ---- step_many: numpy arrays in, one dict of numpy arrays out ----

/// numpy's built-in descriptors of the element types step_many reads and writes (new references
/// from PyArray_DescrFromType, kept for good).
struct Descrs {
  PyObject *f64, *u32, *i32, *b, *u8;
};
const Descrs& descrs() {
  static const Descrs d = [] {
    auto& api = py::detail::npy_api::get();
    return Descrs{api.PyArray_DescrFromType_(py::detail::npy_api::NPY_DOUBLE_),
                  api.PyArray_DescrFromType_(py::detail::npy_api::NPY_UINT32_),
                  api.PyArray_DescrFromType_(py::detail::npy_api::NPY_INT32_),
                  api.PyArray_DescrFromType_(py::detail::npy_api::NPY_BOOL_),
                  api.PyArray_DescrFromType_(py::detail::npy_api::NPY_UINT8_)};
  }();
  return d;
}

/// An input of step_many: a C-contiguous numpy array of T held by reference (null: not given, or
/// not numbers). Not a py::array_t: a default-constructed one allocates an empty array.
template <typename T>
struct InArray {
  py::object obj;
  explicit operator bool() const { return static_cast<bool>(obj); }
  int ndim() const { return py::detail::array_proxy(obj.ptr())->nd; }
  py::ssize_t shape(int i) const { return py::detail::array_proxy(obj.ptr())->dimensions[i]; }
  py::ssize_t size() const {
    py::ssize_t k = 1;
    for (int i = 0; i < ndim(); ++i) k *= shape(i);
    return k;
  }
  const T* data() const { return reinterpret_cast<const T*>(py::detail::array_proxy(obj.ptr())->data); }
};

/// h as a C-contiguous array of T: h itself (no copy) when it is an aligned C-contiguous ndarray of
/// that type already, else a converted copy (numpy's own conversion); null when h is not numbers.
template <typename T>
InArray<T> as_array(py::handle h, PyObject* descr) {
  auto& api = py::detail::npy_api::get();
  if (Py_TYPE(h.ptr()) == api.PyArray_Type_) {
    const auto* a = py::detail::array_proxy(h.ptr());
    constexpr int need = py::detail::npy_api::NPY_ARRAY_C_CONTIGUOUS_ | py::detail::npy_api::NPY_ARRAY_ALIGNED_;
    if ((a->flags & need) == need && (a->descr == descr || api.PyArray_EquivTypes_(a->descr, descr)))
      return {py::reinterpret_borrow<py::object>(h)};
  }
  return {py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(h)};
}

/// A per-sample channel: None, a scalar (broadcast) or an array of n values.
struct Column {
  const double* p = nullptr;
  double scalar = 0;
  bool given = false, broadcast = false;
  InArray<double> keep;
  double operator[](py::ssize_t i) const { return broadcast ? scalar : p[i]; }
};

Column column(py::handle h, py::ssize_t n, const char* name) {
  Column c;
  if (h.is_none()) return c;
  c.given = true;
  c.keep = as_array<double>(h, descrs().f64);
  if (!c.keep) throw std::invalid_argument(std::string(name) + ": expected numbers");
  if (c.keep.ndim() == 0) {
    c.broadcast = true;
    c.scalar = *c.keep.data();
    return c;
  }
  if (c.keep.ndim() != 1 || c.keep.shape(0) != n)
    throw std::invalid_argument(std::string(name) + ": expected " + std::to_string(n) + " values (one per t), got " +
                                std::to_string(c.keep.size()) + " in " + std::to_string(c.keep.ndim()) + " dimension(s)");
  c.p = c.keep.data();
  return c;
}

/// Human joints: None, (n,) for joint 0, or (n, k) with k <= kMaxHumanJoints.
struct Joints {
  const double* p = nullptr;
  py::ssize_t k = 0;
  InArray<double> keep;
};

Joints joints(py::handle h, py::ssize_t n, const char* name) {
  Joints j;
  if (h.is_none()) return j;
  j.keep = as_array<double>(h, descrs().f64);
  if (!j.keep) throw std::invalid_argument(std::string(name) + ": expected numbers");
  if (j.keep.ndim() == 1 && j.keep.shape(0) == n) {
    j.k = 1;
  } else if (j.keep.ndim() == 2 && j.keep.shape(0) == n && j.keep.shape(1) <= kMaxHumanJoints) {
    j.k = j.keep.shape(1);
  } else {
    throw std::invalid_argument(std::string(name) + ": expected shape (" + std::to_string(n) + ",) or (" +
                                std::to_string(n) + ", k) with k <= " + std::to_string(kMaxHumanJoints));
  }
  j.p = j.keep.data();
  return j;
}

/// The output columns of step_many, in the dict's order, with their element types.
enum class Out : int { kF64, kU32, kI32, kBool, kU8 };
constexpr int kOutCols = 14;
constexpr const char* kOutNames[kOutCols] = {"torque", "ref_angle", "ref_velocity", "raw_angle",   "raw_velocity",
                                             "speed",  "period",    "lag",          "gait_phase",  "faults",
                                             "phase",  "heel_strike", "supervisor_mode", "active"};
constexpr Out kOutTypes[kOutCols] = {Out::kF64, Out::kF64, Out::kF64, Out::kF64, Out::kF64, Out::kF64, Out::kF64,
                                     Out::kF64, Out::kF64, Out::kU32, Out::kI32, Out::kBool, Out::kU8,  Out::kU8};

PyObject* out_name(int i) {
  static PyObject* interned[kOutCols] = {};
  if (!interned[0])
    for (int k = 0; k < kOutCols; ++k) interned[k] = PyUnicode_InternFromString(kOutNames[k]);  // kept for good
  return interned[i];
}

/// The output columns: one numpy buffer holding every column (float64 first, so each column is
/// aligned), and each column a 1-D array viewing its part (one allocation for all the data).
struct Outputs {
  py::object block;
  py::object col[kOutCols];
  char* data[kOutCols] = {};
  int ncols = 0;

  Outputs(py::ssize_t n, bool supervised) : ncols(supervised ? kOutCols : kOutCols - 2) {
    auto& api = py::detail::npy_api::get();
    const Descrs& d = descrs();
    static constexpr py::ssize_t kSize[] = {8, 4, 4, 1, 1};
    py::ssize_t offset[kOutCols], total = 0;
    for (int i = 0; i < ncols; ++i) {
      offset[i] = total;
      total += n * kSize[static_cast<int>(kOutTypes[i])];
    }
    py::ssize_t bytes = total > 0 ? total : 1;
    Py_INCREF(d.u8);
    block = py::reinterpret_steal<py::object>(
        api.PyArray_NewFromDescr_(api.PyArray_Type_, d.u8, 1, &bytes, nullptr, nullptr, 0, nullptr));
    if (!block) throw py::error_already_set();
    char* base = py::detail::array_proxy(block.ptr())->data;
    for (int i = 0; i < ncols; ++i) {
      PyObject* descr = nullptr;
      switch (kOutTypes[i]) {
        case Out::kF64: descr = d.f64; break;
        case Out::kU32: descr = d.u32; break;
        case Out::kI32: descr = d.i32; break;
        case Out::kBool: descr = d.b; break;
        case Out::kU8: descr = d.u8; break;
      }
      data[i] = base + offset[i];
      py::ssize_t dim = n;
      Py_INCREF(descr);  // stolen by PyArray_NewFromDescr
      col[i] = py::reinterpret_steal<py::object>(api.PyArray_NewFromDescr_(
          api.PyArray_Type_, descr, 1, &dim, nullptr, data[i],
          py::detail::npy_api::NPY_ARRAY_C_CONTIGUOUS_ | py::detail::npy_api::NPY_ARRAY_ALIGNED_ |
              py::detail::npy_api::NPY_ARRAY_WRITEABLE_,
          nullptr));
      if (!col[i]) throw py::error_already_set();
      // (SetBaseObject steals the reference to the block)
      if (api.PyArray_SetBaseObject_(col[i].ptr(), block.inc_ref().ptr()) < 0) throw py::error_already_set();
    }
  }

  template <typename T>
  T* at(int i) const {
    return reinterpret_cast<T*>(data[i]);
  }

  /// The dict of the columns, keyed by kOutNames.
  PyObject* dict() const {
    PyObject* out = PyDict_New();
    if (!out) return nullptr;
    for (int i = 0; i < ncols; ++i)
      if (PyDict_SetItem(out, out_name(i), col[i].ptr()) < 0) {
        Py_DECREF(out);
        return nullptr;
      }
    return out;
  }
};

PyObject* step_many(PyController& c, PyObject* const (&v)[kStepArgs]) {
  const auto h = [&](int i) { return py::handle(v[i] ? v[i] : Py_None); };
  const InArray<double> t_in = as_array<double>(v[0], descrs().f64);
  if (!t_in) throw py::type_error("step_many(): t: expected numbers (a 1-D array of timestamps, s)");
  if (t_in.ndim() != 1) throw std::invalid_argument("t: expected a 1-D array of timestamps (s)");
  const py::ssize_t n = t_in.shape(0);
  const double* t = t_in.data();
  const Joints ha = joints(h(2), n, "human_angle"), hv = joints(h(3), n, "human_velocity"),
               hc = joints(h(4), n, "human_accel");
  const Column th = column(h(5), n, "thigh_angle"), lf = column(h(6), n, "load_fz");
  const py::handle motor_angle = h(7), motor_velocity = h(8), knee_angle = h(9), knee_velocity = h(10);
  if (!motor_angle.is_none() && !knee_angle.is_none())
    throw std::invalid_argument("give motor_angle (motor side) or knee_angle (joint side), not both");
  if (!motor_velocity.is_none() && !knee_velocity.is_none())
    throw std::invalid_argument("give motor_velocity (motor side) or knee_velocity (joint side), not both");
  const bool knee_a = !knee_angle.is_none(), knee_v = !knee_velocity.is_none();
  const Column ma = column(knee_a ? knee_angle : motor_angle, n, knee_a ? "knee_angle" : "motor_angle");
  const Column mv = column(knee_v ? knee_velocity : motor_velocity, n, knee_v ? "knee_velocity" : "motor_velocity");
  const py::handle seq_in = h(1), estop_in = h(11);
  InArray<std::uint32_t> seq_arr;
  if (!seq_in.is_none()) {
    seq_arr = as_array<std::uint32_t>(seq_in, descrs().u32);
    if (!seq_arr || seq_arr.ndim() != 1 || seq_arr.shape(0) != n)
      throw std::invalid_argument("seq: expected " + std::to_string(n) + " sequence numbers");
  }
  InArray<bool> estop_arr;
  bool estop_scalar = false, estop_broadcast = true;
  if (!estop_in.is_none()) {
    estop_arr = as_array<bool>(estop_in, descrs().b);
    if (!estop_arr) throw std::invalid_argument("estop: expected booleans");
    if (estop_arr.ndim() == 0) {
      estop_scalar = *estop_arr.data();
    } else if (estop_arr.ndim() == 1 && estop_arr.shape(0) == n) {
      estop_broadcast = false;
    } else {
      throw std::invalid_argument("estop: expected " + std::to_string(n) + " values");
    }
  }

  const bool sup = c.supervised();
  const Outputs o(n, sup);
  double *o_tq = o.at<double>(0), *o_ra = o.at<double>(1), *o_rv = o.at<double>(2), *o_wa = o.at<double>(3),
         *o_wv = o.at<double>(4), *o_sp = o.at<double>(5), *o_pe = o.at<double>(6), *o_lg = o.at<double>(7),
         *o_gp = o.at<double>(8);
  std::uint32_t* o_f = o.at<std::uint32_t>(9);
  std::int32_t* o_ph = o.at<std::int32_t>(10);
  bool* o_hs = o.at<bool>(11);
  std::uint8_t *o_md = sup ? o.at<std::uint8_t>(12) : nullptr, *o_ac = sup ? o.at<std::uint8_t>(13) : nullptr;
  const std::uint32_t* seq = seq_arr ? seq_arr.data() : nullptr;
  const bool* es = estop_broadcast ? nullptr : estop_arr.data();
  const double ratio = c.ratio();
  Controller<double>& ctl = c.ctl();
  SupervisedController<double>* sc = sup ? &c.sup() : nullptr;

  // The samples in chunks: the given channels copied column by column into a block of samples (the
  // channels not given stay 0), each sample stepped into a block of commands, the commands copied
  // column by column into the outputs; simple loops over contiguous columns instead of one loop
  // touching two dozen arrays per sample. The GIL stays held: two Python threads never step one
  // controller at once.
  constexpr py::ssize_t kChunk = 16;  // measured: 16 as fast as 64 for the FSM, faster for CLME and MLCM
  // (raw storage: only the samples a short call uses are zeroed, the commands are built in place)
  alignas(Sample<double>) unsigned char sb_bytes[sizeof(Sample<double>) * kChunk];
  alignas(Command<double>) unsigned char cb_bytes[sizeof(Command<double>) * kChunk];
  Sample<double>* sb = reinterpret_cast<Sample<double>*>(sb_bytes);
  Command<double>* cb = reinterpret_cast<Command<double>*>(cb_bytes);
  for (py::ssize_t r = 0; r < std::min(kChunk, n); ++r) new (&sb[r]) Sample<double>{};
  for (py::ssize_t r = 0; r < std::min(kChunk, n); ++r) sb[r].estop = estop_scalar;
  std::uint32_t q = c.next_seq;
  for (py::ssize_t i0 = 0; i0 < n; i0 += kChunk) {
    const py::ssize_t m = std::min(kChunk, n - i0);
    for (py::ssize_t r = 0; r < m; ++r) sb[r].t = t[i0 + r];
    if (seq) {
      for (py::ssize_t r = 0; r < m; ++r) sb[r].seq = seq[i0 + r];
    } else {
      for (py::ssize_t r = 0; r < m; ++r) sb[r].seq = q + static_cast<std::uint32_t>(r);
    }
    const auto human = [&](const Joints& jt, double(Sample<double>::*f)[kMaxHumanJoints]) {
      if (jt.k == kMaxHumanJoints) {  // the usual (n, 6) array: one fixed-size copy per sample
        for (py::ssize_t r = 0; r < m; ++r)
          std::memcpy(sb[r].*f, jt.p + (i0 + r) * kMaxHumanJoints, sizeof(double) * kMaxHumanJoints);
      } else {
        for (py::ssize_t r = 0; r < m; ++r)
          for (py::ssize_t j = 0; j < jt.k; ++j) (sb[r].*f)[j] = jt.p[(i0 + r) * jt.k + j];
      }
    };
    human(ha, &Sample<double>::human_angle);
    human(hv, &Sample<double>::human_velocity);
    human(hc, &Sample<double>::human_accel);
    const auto channel = [&](const Column& col, double Sample<double>::*f, double scale) {
      if (!col.given) return;
      if (col.broadcast) {
        for (py::ssize_t r = 0; r < m; ++r) sb[r].*f = col.scalar * scale;
      } else {
        for (py::ssize_t r = 0; r < m; ++r) sb[r].*f = col.p[i0 + r] * scale;
      }
    };
    channel(th, &Sample<double>::thigh_angle, 1.0);
    channel(lf, &Sample<double>::load_fz, 1.0);
    channel(ma, &Sample<double>::motor_angle, knee_a ? ratio : 1.0);
    channel(mv, &Sample<double>::motor_velocity, knee_v ? ratio : 1.0);
    if (es)
      for (py::ssize_t r = 0; r < m; ++r) sb[r].estop = es[i0 + r];
    for (py::ssize_t r = 0; r < m; ++r) {
      // built in place: copying a returned temporary reads its 8-byte stores back 16 bytes at a time
      // (a store-forwarding stall that cost more than the FSM step itself)
      new (&cb[r]) Command<double>(ctl.step(sb[r]));
      if (sc) {
        o_md[i0 + r] = static_cast<std::uint8_t>(sc->supervisor().mode);
        o_ac[i0 + r] = static_cast<std::uint8_t>(sc->active());
      }
    }
    q = sb[m - 1].seq + 1;
    const auto put = [&](auto* dst, auto Command<double>::*f) {
      for (py::ssize_t r = 0; r < m; ++r) dst[i0 + r] = cb[r].*f;
    };
    put(o_tq, &Command<double>::torque);
    put(o_ra, &Command<double>::ref_angle);
    put(o_rv, &Command<double>::ref_velocity);
    put(o_wa, &Command<double>::raw_angle);
    put(o_wv, &Command<double>::raw_velocity);
    put(o_sp, &Command<double>::speed);
    put(o_pe, &Command<double>::period);
    put(o_lg, &Command<double>::lag);
    put(o_gp, &Command<double>::gait_phase);
    put(o_f, &Command<double>::faults);
    put(o_ph, &Command<double>::phase);
    put(o_hs, &Command<double>::heel_strike);
  }
  c.next_seq = q;
  PyObject* out = o.dict();
  if (!out) throw py::error_already_set();
  return out;
}

PyObject* step_many_fastcall(PyObject* self, PyObject* const* args, Py_ssize_t nargs, PyObject* kwnames) {
  PyObject* v[kStepArgs] = {};
  if (!parse_step_args("step_many", args, nargs, kwnames, v)) return nullptr;
  return guarded([&] { return step_many(self_controller(self), v); });
}


py::dict counters_dict(const FaultCounters& fc) {
  py::dict faults;
  for (int b = 0; b < kFaultBitCount; ++b)
    if (fc.count[b]) faults[fault_name(1u << b)] = fc.count[b];
  py::dict d;
  d["steps"] = fc.steps;
  d["faulty_steps"] = fc.faulty_steps;
  d["faults"] = faults;
  return d;
}

const char* safe_state_name(SafeState s) {
  return s == SafeState::kDamping ? "damping" : s == SafeState::kZeroTorque ? "zero_torque" : "hold";
}

py::dict supervisor_params_dict(const SupervisorParams<double>& p) {
  py::dict d;
  d["gear_ratio"] = p.gear_ratio;
  d["torque_constant"] = p.torque_constant;
  d["current_continuous"] = p.current_continuous;
  d["current_peak"] = p.current_peak;
  d["angle_min"] = p.angle_min;
  d["angle_max"] = p.angle_max;
  d["soft_zone"] = p.soft_zone;
  d["soft_stiffness"] = p.soft_stiffness;
  d["velocity_limit"] = p.velocity_limit;
  d["torque_limit"] = p.torque_limit;
  d["torque_rate_limit"] = p.torque_rate_limit;
  d["nominal_dt"] = p.nominal_dt;
  d["stale_periods"] = p.stale_periods;
  d["fault_latch_time"] = p.fault_latch_time;
  d["safe_state"] = safe_state_name(p.safe_state);
  d["estop_action"] = p.estop_action == EstopAction::kZeroTorque ? "zero_torque" : "safe_state";
  d["safe_damping"] = p.safe_damping;
  d["hold_stiffness"] = p.hold_stiffness;
  d["hold_damping"] = p.hold_damping;
  d["safe_torque_limit"] = p.safe_torque_limit;
  d["soft_start_time"] = p.soft_start_time;
  d["fade_out_time"] = p.fade_out_time;
  return d;
}

}  // namespace

void bind_controller(py::module_& m) {
  py::class_<PyCommand>(m, "Command", "What one step produced (tandem::Command, SI units).")
      .def_property_readonly("torque", [](const PyCommand& c) { return c.c.torque; },
                             "N m at the knee joint, after every limit (the supervisor's too, when there is one)")
      .def_property_readonly("ref_angle", [](const PyCommand& c) { return c.c.ref_angle; }, "rad, knee reference")
      .def_property_readonly("ref_velocity", [](const PyCommand& c) { return c.c.ref_velocity; }, "rad/s")
      .def_property_readonly("raw_angle", [](const PyCommand& c) { return c.c.raw_angle; },
                             "rad, unfiltered mapping output (CLME Eq. 1, MLCM map)")
      .def_property_readonly("raw_velocity", [](const PyCommand& c) { return c.c.raw_velocity; }, "rad/s")
      .def_property_readonly("speed", [](const PyCommand& c) { return c.c.speed; }, "m/s, walking speed estimate (MLCM)")
      .def_property_readonly("period", [](const PyCommand& c) { return c.c.period; }, "s, gait period estimate (MLCM)")
      .def_property_readonly("lag", [](const PyCommand& c) { return c.c.lag; }, "s, motion lag in use (MLCM)")
      .def_property_readonly("faults", [](const PyCommand& c) { return c.c.faults; },
                             "fault bits of this step (tandem.Fault)")
      .def_property_readonly("phase", [](const PyCommand& c) { return c.c.phase; }, "FSM phase, -1 when not applicable")
      .def_property_readonly("gait_phase", [](const PyCommand& c) { return c.c.gait_phase; },
                             "continuous gait phase 0..1, -1 when not applicable")
      .def_property_readonly("heel_strike", [](const PyCommand& c) { return c.c.heel_strike; },
                             "a heel strike was detected in this step")
      .def_property_readonly("supervisor_mode", [](const PyCommand& c) { return c.mode; },
                             "the supervisor's mode after this step (tandem.SupervisorMode), -1 without a supervisor")
      .def_property_readonly("active", [](const PyCommand& c) { return c.active; },
                             "index of the active controller of the fallback chain (0: the primary)")
      .def("__repr__", [](const PyCommand& c) {
        return "Command(torque=" + std::to_string(c.c.torque) + ", ref_angle=" + std::to_string(c.c.ref_angle) +
               ", faults=0x" + py::str(py::int_(c.c.faults).attr("__format__")("x")).cast<std::string>() +
               ", supervisor_mode=" + std::to_string(c.mode) + ")";
      });

  py::class_<PyController>(m, "Controller",
                           "A knee controller loaded from its parameter file (tandem.load_controller), bare or behind "
                           "its safety supervisor. Inputs in tandem's conventions: SI, motor-side encoder angle "
                           "(motor_angle = knee angle x transmission_ratio), load compression positive.")
      .def_static("_load", &PyController::load, py::arg("path"), py::arg("supervised"), py::arg("supervisor"),
                  py::arg("rate_hz"))
      .def_property_readonly("name", [](const PyController& c) { return std::string(c.ctl().name()); },
                             "\"clme\", \"mlcm\", \"fsm\", ... or \"supervised\"")
      .def_property_readonly("method", [](const PyController& c) { return c.info().method; },
                             "the parameter file's method")
      .def_property_readonly("params_name", [](const PyController& c) { return c.info().name; })
      .def_property_readonly("params_path", [](const PyController& c) { return c.info().path; })
      .def_property_readonly("params_hash", [](const PyController& c) { return c.info().hash; },
                             "FNV-1a 64 of the parameter file (its identity in reports and logs)")
      .def_property_readonly("params_source", [](const PyController& c) { return c.info().source; })
      .def_property_readonly("activity", [](const PyController& c) { return c.info().activity; })
      .def_property_readonly("hip_angle_def", [](const PyController& c) { return std::string(io::to_string(c.info().hip_angle_def)); },
                             "what the file's hip input is: hip_joint or thigh_inclination")
      .def_property_readonly("transmission_ratio", &PyController::ratio,
                             "motor rad per joint rad of the knee drive (motor_angle = knee_angle x ratio)")
      .def_property_readonly("supervised", &PyController::supervised)
      .def_property_readonly("rate_hz", &PyController::rate_hz, "Hz, the control rate (the parameter file's control_rate unless given); the supervisor's period")
      .def_readwrite("next_seq", &PyController::next_seq,
                     "sequence number the next step without `seq` uses (reset() sets 0)")
      .def("reset", &PyController::reset,
           "Back to the initial state (activation); a supervisor returns to disabled (call enable()).")
      .def("counters", [](const PyController& c) { return counters_dict(c.ctl().counters()); },
           "Steps, faulty steps and how often each fault bit was raised since reset().")
      .def(
          "gains",
          [](const PyController& c) -> py::object {
            const JointGains<double> g = c.ctl().gains();
            if (!g.valid) return py::none();
            return py::make_tuple(g.stiffness, g.damping);
          },
          "(stiffness N m/rad, damping N m s/rad) of the joint torque law of the last step (the active "
          "controller's, before the supervisor), or None for a controller without one.")
      // supervisor
      .def("enable", [](PyController& c) { c.sup().enable(); }, "Supervisor: soft start (the torque ramps in).")
      .def("disable", [](PyController& c) { c.sup().disable(); }, "Supervisor: fade out.")
      .def("request_clear", [](PyController& c) { c.sup().request_clear(); },
           "Supervisor: clear a latched fault or estop at the next step (granted only on a clean sample).")
      .def_property_readonly("mode", [](const PyController& c) { return static_cast<int>(c.sup().supervisor().mode); },
                             "Supervisor mode (tandem.SupervisorMode)")
      .def_property_readonly("supervisor_scale", [](const PyController& c) { return c.sup().supervisor().scale; },
                             "soft-start / fade-out factor 0..1 of the last step")
      .def_property_readonly("latched_cause",
                             [](const PyController& c) { return c.sup().supervisor().latched_cause; },
                             "fault bits that latched (0 when not latched)")
      .def_property_readonly("hold_angle", [](const PyController& c) { return c.sup().supervisor().hold_angle; },
                             "rad, the angle the hold safe state holds (captured when a fault latched)")
      .def_property_readonly("active", [](const PyController& c) { return c.sup().active(); })
      .def("supervisor_params", [](const PyController& c) { return supervisor_params_dict(c.stack()->supervisor_params); },
           "The supervisor's parameters (SI), as loaded and with the control rate applied.")
      .def(
          "drain_fault_log",
          [](PyController& c) {
            py::list out;
            FaultLogEntry<double> e;
            while (c.sup().supervisor().log.pop(e))
              out.append(py::dict(py::arg("kind") = to_string(e.kind), py::arg("cause") = e.cause,
                                  py::arg("seq") = e.seq, py::arg("t") = e.t, py::arg("value") = e.value));
            return out;
          },
          "The supervisor's fault-log entries since the last call (kind, cause bits, seq, t, value), oldest first.")
      .def("__repr__", [](const PyController& c) {
        return "<tandem.Controller " + c.info().method + " '" + c.info().name + "'" +
               (c.supervised() ? " supervised at " + std::to_string(c.rate_hz()) + " Hz" : "") + ">";
      });

  // step(): the fast-call entry (step_fastcall above), with the signature shown by help() and inspect.
  static PyMethodDef step_def = {
      "step", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(&step_fastcall)), METH_FASTCALL | METH_KEYWORDS,
      "step($self, t, *, seq=None, human_angle=None, human_velocity=None, human_accel=None, thigh_angle=0.0, "
      "load_fz=0.0, motor_angle=None, motor_velocity=None, knee_angle=None, knee_velocity=None, estop=False)\n--\n\n"
      // the first line as pybind11 writes its signatures (scripts/make_python_stub.py reads it)
      "step(self: tandem._tandem.Controller, t: float, *, seq: object = None, human_angle: object = None, "
      "human_velocity: object = None, human_accel: object = None, thigh_angle: float = 0.0, load_fz: float = 0.0, "
      "motor_angle: object = None, motor_velocity: object = None, knee_angle: object = None, knee_velocity: object = "
      "None, estop: bool = False) -> tandem._tandem.Command\n\n"
      R"doc(One control step for one sample; returns a Command.

t: s, timestamp. seq: sequence number (default: one more than the last step's).
human_angle / human_velocity / human_accel: up to 6 numbers each (rad, rad/s, rad/s^2), the observed
human joints in the parameter file's order (CLME: sound hip, sound knee). thigh_angle: rad,
prosthetic-side hip input (MLCM). load_fz: N, prosthesis load cell, compression positive.
motor_angle / motor_velocity: the knee encoder, motor side (rad, rad/s); or knee_angle /
knee_velocity on the joint side (multiplied by transmission_ratio). estop: emergency stop.)doc"};
  // step_many(): the same (step_many_fastcall above).
  static PyMethodDef step_many_def = {
      "step_many", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(&step_many_fastcall)),
      METH_FASTCALL | METH_KEYWORDS,
      "step_many($self, t, *, seq=None, human_angle=None, human_velocity=None, human_accel=None, thigh_angle=None, "
      "load_fz=None, motor_angle=None, motor_velocity=None, knee_angle=None, knee_velocity=None, estop=None)\n--\n\n"
      "step_many(self: tandem._tandem.Controller, t: numpy.ndarray[numpy.float64], *, seq: object = None, "
      "human_angle: object = None, human_velocity: object = None, human_accel: object = None, thigh_angle: object = "
      "None, load_fz: object = None, motor_angle: object = None, motor_velocity: object = None, knee_angle: object = "
      "None, knee_velocity: object = None, estop: object = None) -> dict\n\n"
      R"doc(One step per entry of t (numpy arrays, the fields of step()); continues from the current state.

human_*: shape (n,) for joint 0 or (n, k), k <= 6; the other channels shape (n,) or a scalar (the same
every step). float64 C-contiguous arrays (uint32 for seq, bool for estop) are read in place, anything
else is converted first. Returns a dict of numpy arrays, one entry per sample: torque, ref_angle,
ref_velocity, raw_angle, raw_velocity, speed, period, lag, gait_phase (float64), faults (uint32),
phase (int32), heel_strike (bool), and with a supervisor supervisor_mode and active (uint8); the
arrays are views of one buffer allocated per call.)doc"};
  py::object cls = m.attr("Controller");
  for (PyMethodDef* def : {&step_def, &step_many_def}) {
    PyObject* descr = PyDescr_NewMethod(reinterpret_cast<PyTypeObject*>(cls.ptr()), def);
    if (!descr) throw py::error_already_set();
    cls.attr(def->ml_name) = py::reinterpret_steal<py::object>(descr);
  }
}

}  // namespace tandem::python
