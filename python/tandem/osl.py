"""tandem controllers with the Open Source Leg's conventions (docs/python.md, "Open Source Leg").

The Open Source Leg library (``opensourceleg``) works on the joint side: ``actuator.output_position``
and ``output_velocity`` in rad and rad/s (motor side divided by its ``gear_ratio``), torques in N m
at the joint (``set_output_torque``), an impedance law tau = k (theta_eq - theta) - b dtheta run by
the actuator itself (``set_output_impedance(k, b)`` and ``set_output_position(theta_eq)``), and a
load cell whose ``fz`` is in N, positive downward (the docstring of its load cell: "in quiet
standing, a negative Fz value is expected"). tandem's controllers take SI inputs with the knee
flexed positive, the motor-side encoder (knee x the parameter file's transmission_ratio) and the
load compression positive. ``KneeController`` converts both ways, one table:

======================  ==========================================  ===========================
quantity                Open Source Leg                              tandem
======================  ==========================================  ===========================
knee angle              ``output_position`` rad (joint side)         knee_sign (angle - offset)
knee velocity           ``output_velocity`` rad/s                    knee_sign velocity
motor side              ``motor_position`` = output x gear_ratio     knee x transmission_ratio
load                    ``loadcell.fz`` N, positive downward         load_sign fz (default -1)
torque out              ``set_output_torque`` N m at the joint       knee_sign torque
impedance out           k N m/rad, b N m s/rad, theta_eq rad         see impedance_from()
======================  ==========================================  ===========================

Nothing here imports ``opensourceleg``: the adapter reads and writes plain numbers, and
``read_leg()`` / ``apply()`` use only the attribute names above, so it runs against the real
library, a recorded trial or a test double alike.
"""
from __future__ import annotations

import dataclasses
import math
import warnings
from typing import Any, Optional, Sequence, Union

from . import Controller, Fault, SupervisorMode, load_controller

#: The Open Source Leg knee's gear ratio (9 x 83/18, its examples and robots/osl.py).
OSL_KNEE_GEAR_RATIO: float = 9.0 * 83.0 / 18.0

Numbers = Union[None, float, Sequence[float]]


@dataclasses.dataclass
class KneeCommand:
    """One step's output in the Open Source Leg's conventions (joint side, SI).

    torque: N m for ``set_output_torque``. stiffness, damping, theta_eq: the impedance command for an
    actuator running its own loop (``set_output_impedance(k=stiffness, b=damping)``,
    ``set_output_position(theta_eq)``); at the sample it gives exactly ``torque``
    (impedance_from()). faults: tandem.Fault bits; mode: tandem.SupervisorMode (-1 without a
    supervisor)."""
    torque: float
    stiffness: float
    damping: float
    theta_eq: float
    faults: int
    mode: int
    ref_angle: float  #: rad, the controller's knee reference in the leg's angle convention
    phase: int = -1   #: the FSM's phase (0 early stance .. 3 swing extension), -1 for other methods

    @property
    def fault_names(self) -> list[str]:
        return Fault.names(self.faults)  # type: ignore[attr-defined]


def impedance_from(torque: float, theta: float, dtheta: float, stiffness: float, damping: float) -> tuple[float, float, float]:
    """(k, b, theta_eq) of the actuator law k (theta_eq - theta) - b dtheta that gives `torque` at
    (theta, dtheta) with the stiffness and damping of the controller's own law: k = stiffness,
    b = damping, theta_eq = theta + (torque + b dtheta) / k. With k = 0 (no stiffness to aim with),
    theta_eq = theta and the law is pure damping (its torque is -b dtheta, not `torque`)."""
    k = max(float(stiffness), 0.0)
    b = max(float(damping), 0.0)
    if not (k > 0.0) or not math.isfinite(k):
        return 0.0, b, float(theta)
    return k, b, float(theta) + (float(torque) + b * float(dtheta)) / k


class KneeController:
    """A tandem controller behind its supervisor, with the Open Source Leg's conventions.

    params: a parameter file (any method). supervisor: as load_controller (default True: the file's
    supervisor block, else the defaults; a path for a supervisor file). rate_hz: the loop rate
    (default: the file's control_rate; the OSL's SoftRealtimeLoop dt is 1 / rate_hz). gear_ratio: the OSL actuator's (for motor-side
    readings and the check against the supervisor's current limits). load_sign: tandem load =
    load_sign x fz (-1: the OSL's positive-downward Fz). knee_sign, knee_offset: tandem knee =
    knee_sign (output_position - knee_offset), for a leg homed or mounted differently. enable: start
    the supervisor's soft start at once (else call enable())."""

    def __init__(self, params: Any, supervisor: Any = True, *, rate_hz: Optional[float] = None,
                 gear_ratio: float = OSL_KNEE_GEAR_RATIO, load_sign: float = -1.0, knee_sign: float = 1.0,
                 knee_offset: float = 0.0, enable: bool = True):
        if not (math.isfinite(gear_ratio) and gear_ratio > 0):
            raise ValueError(f"gear_ratio: expected a positive number, got {gear_ratio}")
        if load_sign not in (-1.0, 1.0) or knee_sign not in (-1.0, 1.0):
            raise ValueError("load_sign and knee_sign: expected +1 or -1")
        if not math.isfinite(knee_offset):
            raise ValueError(f"knee_offset: expected a finite angle in rad, got {knee_offset}")
        self.controller: Controller = params if isinstance(params, Controller) else load_controller(
            params, supervisor=supervisor, rate_hz=rate_hz)
        if not self.controller.supervised:
            raise ValueError("KneeController: the controller must run behind its supervisor (supervisor=True or a file)")
        self.gear_ratio = float(gear_ratio)
        self.load_sign = float(load_sign)
        self.knee_sign = float(knee_sign)
        self.knee_offset = float(knee_offset)
        sup = self.controller.supervisor_params()
        self.supervisor_gear_ratio: float = float(sup["gear_ratio"])
        if abs(self.supervisor_gear_ratio - self.gear_ratio) > 1e-9 * self.gear_ratio:
            warnings.warn(f"tandem.osl: the supervisor's gear_ratio ({self.supervisor_gear_ratio:g}) is not the "
                          f"leg's ({self.gear_ratio:g}): its motor-current limits assume the supervisor's; give a "
                          "supervisor file for this actuator", stacklevel=2)
        self._sup = sup
        #: whether the controller has a joint impedance law (Controller.gains()); without one only
        #: torque output is offered (apply(..., "impedance") refuses)
        self.has_impedance: bool = self.controller.gains() is not None
        if enable:
            self.controller.enable()

    # -- lifecycle ---------------------------------------------------------------------------------
    def enable(self) -> None:
        self.controller.enable()

    def disable(self) -> None:
        self.controller.disable()

    def reset(self) -> None:
        self.controller.reset()

    # -- one step ------------------------------------------------------------------------------------
    def update(self, t: float, knee_angle: float, knee_velocity: float, loadcell_fz: float = 0.0, *,
               human_angle: Numbers = None, human_velocity: Numbers = None, human_accel: Numbers = None,
               thigh_angle: float = 0.0, estop: bool = False) -> KneeCommand:
        """One control step from the leg's readings (joint side, OSL conventions; t in s). The human
        inputs (sound hip and knee for CLME, the prosthetic-side thigh for MLCM) are in tandem's
        conventions (rad, flexion positive). Returns a KneeCommand in the leg's conventions."""
        theta = self.knee_sign * (float(knee_angle) - self.knee_offset)
        dtheta = self.knee_sign * float(knee_velocity)
        c = self.controller.step(t, human_angle=human_angle, human_velocity=human_velocity, human_accel=human_accel,
                                 thigh_angle=thigh_angle, load_fz=self.load_sign * float(loadcell_fz),
                                 knee_angle=theta, knee_velocity=dtheta, estop=estop)
        k, b = self._gains(c.supervisor_mode)
        k, b, eq = impedance_from(c.torque, theta, dtheta, k, b)
        return KneeCommand(torque=self.knee_sign * c.torque, stiffness=k, damping=b,
                           theta_eq=self.knee_sign * eq + self.knee_offset, faults=int(c.faults),
                           mode=int(c.supervisor_mode), ref_angle=self.knee_sign * c.ref_angle + self.knee_offset,
                           phase=int(c.phase))

    def _gains(self, mode: int) -> tuple[float, float]:
        """Stiffness and damping of the law that produced this step's torque: the active controller's
        (scaled by the supervisor's soft-start / fade-out factor) while it drives the knee, else the
        supervisor's safe state (damping, hold or zero torque)."""
        if mode in (SupervisorMode.SOFT_START, SupervisorMode.ACTIVE, SupervisorMode.FADE_OUT):
            g = self.controller.gains()
            if g is not None:
                s = self.controller.supervisor_scale
                return g[0] * s, g[1] * s
            return 0.0, 0.0
        if mode in (SupervisorMode.FAULTED, SupervisorMode.ESTOP):
            state = self._sup["safe_state"]
            if mode == SupervisorMode.ESTOP and self._sup["estop_action"] == "zero_torque":
                return 0.0, 0.0
            if state == "damping":
                return 0.0, float(self._sup["safe_damping"])
            if state == "hold":
                return float(self._sup["hold_stiffness"]), float(self._sup["hold_damping"])
        return 0.0, 0.0

    # -- the leg's objects ------------------------------------------------------------------------------
    def read_leg(self, t: float, knee: Any, loadcell: Any = None, *, motor_side: bool = False,
                 **human: Any) -> KneeCommand:
        """update() from an Open Source Leg actuator (``output_position``, ``output_velocity``; with
        motor_side=True ``motor_position`` / ``motor_velocity`` divided by this gear_ratio) and load
        cell (``fz``; None: no load cell, 0 N)."""
        if motor_side:
            angle = float(knee.motor_position) / self.gear_ratio
            velocity = float(knee.motor_velocity) / self.gear_ratio
        else:
            angle = float(knee.output_position)
            velocity = float(knee.output_velocity)
        fz = 0.0 if loadcell is None else float(loadcell.fz)
        return self.update(t, angle, velocity, fz, **human)

    def apply(self, knee: Any, command: KneeCommand, output: str = "torque") -> None:
        """Sends a command to an Open Source Leg actuator already in the matching control mode:
        output="torque": ``set_output_torque(torque)``; output="impedance":
        ``set_output_impedance(k=stiffness, b=damping)`` then ``set_output_position(theta_eq)``
        (ValueError for a controller without an impedance law: its torque cannot be expressed so)."""
        if output == "torque":
            knee.set_output_torque(command.torque)
        elif output == "impedance":
            if not self.has_impedance:
                raise ValueError(f"tandem.osl: the {self.controller.method} controller has no joint impedance law; "
                                 "use output='torque'")
            knee.set_output_impedance(k=command.stiffness, b=command.damping)
            knee.set_output_position(command.theta_eq)
        else:
            raise ValueError(f"output: expected 'torque' or 'impedance', got {output!r}")


__all__ = ["OSL_KNEE_GEAR_RATIO", "KneeCommand", "KneeController", "impedance_from"]

