// The C ABI of include/tandem/capi/tandem.h: a ControllerStack (controller + supervisor) behind an
// opaque handle. No exception crosses the boundary.
#include "tandem/capi/tandem.h"

#include <cstring>
#include <exception>
#include <memory>
#include <new>
#include <string>

#include "tandem/runtime/log.hpp"
#include "tandem/runtime/runner.hpp"

static_assert(TANDEM_MAX_HUMAN_JOINTS == tandem::kMaxHumanJoints);

struct tandem_controller {
  std::unique_ptr<tandem::runtime::ControllerStack> stack;
};

namespace {
thread_local std::string g_error;

void set_error(const std::string& e) {
  try {
    g_error = e;
  } catch (...) {
    // no memory for the message: keep the previous one
  }
}

// Every create call: `fn` names the call in the error message; `side` kNone checks no side.
tandem_controller* create(const char* fn, const char* param_path, const char* supervisor_path, double rate_hz,
                          tandem::io::Side side = tandem::io::Side::kNone) {
  if (!param_path) {
    set_error(std::string(fn) + ": param_path is NULL");
    return nullptr;
  }
  try {
    if (side != tandem::io::Side::kNone)
      tandem::io::check_prosthetic_side(tandem::io::read_param_info(param_path), side,
                                        std::string(fn) + ": prosthetic_side " + tandem::io::to_string(side));
    auto c = std::make_unique<tandem_controller>();
    c->stack = tandem::runtime::make_controller_stack(param_path, rate_hz, supervisor_path ? supervisor_path : "");
    set_error("");
    return c.release();
  } catch (const std::exception& e) {
    set_error(std::string(fn) + ": " + e.what());
  } catch (...) {
    set_error(std::string(fn) + ": unknown error");
  }
  return nullptr;
}

tandem::Sample<double> to_sample(const tandem_sample& s) {
  tandem::Sample<double> o;
  tandem::runtime::copy_sample_channels(o, s);
  return o;
}
}  // namespace

extern "C" {

int tandem_abi_version(void) { return TANDEM_ABI_VERSION; }

tandem_controller* tandem_create_with_supervisor(const char* param_path, const char* supervisor_path, double rate_hz) {
  return create("tandem_create_with_supervisor", param_path, supervisor_path, rate_hz);
}

tandem_controller* tandem_create(const char* param_path, double rate_hz) {
  return create("tandem_create", param_path, nullptr, rate_hz);
}

tandem_controller* tandem_create_for_side(const char* param_path, const char* supervisor_path, double rate_hz,
                                          int prosthetic_side) {
  if (prosthetic_side != TANDEM_PROSTHETIC_LEFT && prosthetic_side != TANDEM_PROSTHETIC_RIGHT) {
    set_error("tandem_create_for_side: prosthetic_side: expected TANDEM_PROSTHETIC_LEFT (1) or TANDEM_PROSTHETIC_RIGHT "
              "(2), got " + std::to_string(prosthetic_side));
    return nullptr;
  }
  return create("tandem_create_for_side", param_path, supervisor_path, rate_hz,
                prosthetic_side == TANDEM_PROSTHETIC_LEFT ? tandem::io::Side::kLeft : tandem::io::Side::kRight);
}

int tandem_step(tandem_controller* c, const tandem_sample* in, tandem_command* out) {
  if (!c || !in || !out) {
    if (out) {
      std::memset(out, 0, sizeof(*out));
      out->faults = tandem::kFaultSafeState;
      out->phase = -1;
    }
    set_error("tandem_step: NULL argument");
    return -1;
  }
  tandem::SupervisedController<double>& sc = c->stack->supervised;
  const tandem::Command<double> k = sc.step(to_sample(*in));
  out->torque = k.torque;
  out->ref_angle = k.ref_angle;
  out->ref_velocity = k.ref_velocity;
  out->raw_angle = k.raw_angle;
  out->raw_velocity = k.raw_velocity;
  out->speed = k.speed;
  out->period = k.period;
  out->lag = k.lag;
  out->faults = k.faults;
  out->phase = k.phase;
  out->heel_strike = k.heel_strike ? 1 : 0;
  out->supervisor_mode = static_cast<int32_t>(sc.supervisor().mode);
  return 0;
}

void tandem_reset(tandem_controller* c) {
  if (c) c->stack->supervised.reset();
}
void tandem_enable(tandem_controller* c) {
  if (c) c->stack->supervised.enable();
}
void tandem_disable(tandem_controller* c) {
  if (c) c->stack->supervised.disable();
}
void tandem_request_clear(tandem_controller* c) {
  if (c) c->stack->supervised.request_clear();
}
void tandem_destroy(tandem_controller* c) { delete c; }

const char* tandem_last_error(void) { return g_error.c_str(); }

const char* tandem_fault_name(uint32_t bit) {
  if (bit == 0 || (bit & (bit - 1)) != 0 || bit >= (1u << tandem::kFaultBitCount)) return nullptr;
  return tandem::fault_name(bit);
}

const char* tandem_mode_name(int32_t mode) {
  if (mode < static_cast<int32_t>(tandem::SupervisorMode::kDisabled) ||
      mode > static_cast<int32_t>(tandem::SupervisorMode::kEstop))
    return nullptr;
  return tandem::to_string(static_cast<tandem::SupervisorMode>(mode));
}

}  // extern "C"
