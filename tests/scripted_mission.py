"""Scripted stand-ins for the vehicle around the mission's blocks, at a
batch width (component-major ports, drake_quad.plants.width), for the
width tests of the supervisor and the capsules. Not a test module (no
``test_`` prefix): tests/test_mission_supervisor_width.py and
tests/test_mission_capsules_width.py import it.

- :class:`ScriptedVehicles`: n vehicles closing the loop around a
  supervisor with elementwise arithmetic only, so a width-n script gives
  each sample the floats a width-1 script gives it;
- :class:`ScriptedSignals`: time functions per sample on component-major
  output ports.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_quad.mission.supervisor.modes import ControllerMode

# Where each sample's vehicle sees its capsule (x, y) during retrieval,
# per retrieval sortie: near the stored points of the width test's plans,
# except sample 2's (never in view).
CAPSULES = [[(2.0, 1.5)], [(2.0, 1.5), (-1.5, 2.0)], [(6.3, -2.2)]]


class ScriptedVehicles(LeafSystem):
    """n scripted vehicles: each follows its supervisor's reference with a
    first-order lag on its skids, its arm follows the arm command, the hand
    holds while the fingers are closed, and the camera sees the capsule of
    the current retrieval sortie within ``VIEW`` while enabled.

    .. pydrake_system::

        name: ScriptedVehicles
        input_ports:
        - reference
        - arm_command
        - gripper_command
        - camera_enabled
        - controller_mode
        - thrust_limit
        - unload
        output_ports:
        - state
        - U
        - arm_state
        - holding
        - capsule_position_W
        - capsule_valid
        - capsule_age

    Every port is the supervisor's of the same name, n-fold. ``capsules``:
    per sample, the capsule (x, y) of each retrieval sortie (the last one
    repeats); ``params``: the SupervisorParams (skid height).
    """

    PERIOD = 0.02      # [s] the vehicles' update (offset half a period)
    VIEW = 2.0         # [m] horizontal range at which the camera sees
    HOVER_U1 = 2.0 * 9.81
    GROUND_U1 = 2.0    # [N] below the touchdown thrust: the ground carries it

    def __init__(self, n, capsules, params):
        super().__init__()
        self.n = n
        self._skid = params.skid_height
        k = max(len(c) for c in capsules)
        caps = np.array([[c[min(i, len(c) - 1)] for c in capsules]
                         for i in range(k)])
        self._cx, self._cy = caps[..., 0], caps[..., 1]
        self._last = np.array([len(c) - 1 for c in capsules])
        self._cols = np.arange(n)
        self._ref = self.DeclareVectorInputPort("reference", 18 * n)
        self._arm_cmd = self.DeclareVectorInputPort("arm_command", 2 * n)
        self._grip = self.DeclareVectorInputPort("gripper_command", n)
        self._cam = self.DeclareVectorInputPort("camera_enabled", n)
        self._mode = self.DeclareVectorInputPort("controller_mode", n)
        self._limit = self.DeclareVectorInputPort("thrust_limit", n)
        self._sortie = self.DeclareVectorInputPort("unload", n)
        x0 = np.zeros((12, n))
        x0[6] = self._skid
        # state 12, U 4, arm 2, holding 1, capsule p 3, valid 1, age 1,
        # retrieval sorties counted 1, unload seen 1.
        layout = dict(state=12, U=4, arm_state=2, holding=1,
                      capsule_position_W=3, capsule_valid=1, capsule_age=1,
                      count=1, seen=1)
        init = dict(state=x0, capsule_age=np.full((1, n), math.inf))
        rows, slices, k = [], {}, 0
        for name, size in layout.items():
            rows.append(init.get(name, np.zeros((size, n))))
            slices[name] = slice(k * n, (k + size) * n)
            k += size
        self._rows = k
        self._x = self.DeclareDiscreteState(BasicVector(
            np.vstack(rows).ravel()))
        self.DeclarePeriodicDiscreteUpdateEvent(self.PERIOD, self.PERIOD / 2,
                                                self._update)
        for name in ("state", "U", "arm_state", "holding",
                     "capsule_position_W", "capsule_valid", "capsule_age"):
            sl = slices[name]
            self.DeclareVectorOutputPort(
                name, sl.stop - sl.start,
                lambda c, o, sl=sl: o.SetFromVector(
                    c.get_discrete_state(self._x).get_value()[sl]),
                prerequisites_of_calc={self.discrete_state_ticket(self._x)})

    def _update(self, context, discrete_state):
        n, skid = self.n, self._skid
        old = context.get_discrete_state(self._x).get_value().reshape(
            self._rows, n)
        new = old.copy()
        ref = self._ref.Eval(context).reshape(18, n)
        x, xn = old[:12], new[:12]
        for i_pos, i_ref in ((6, 9), (8, 12), (10, 15)):    # z, x, y
            p = x[i_pos] + 0.1 * (ref[i_ref] - x[i_pos])
            if i_pos == 6:
                p = np.maximum(p, skid)
            xn[i_pos] = p
            xn[i_pos + 1] = (p - x[i_pos]) / self.PERIOD
        xn[4] = ref[6]                                       # psi
        grounded = (xn[6] <= skid) & (ref[9] < skid)
        mode = self._mode.Eval(context)
        U1 = np.where(grounded, self.GROUND_U1, self.HOVER_U1)
        U1 = np.where(mode == float(ControllerMode.MOTORS_OFF), 0.0, U1)
        new[12] = np.minimum(U1, self._limit.Eval(context))
        q = old[16] + 0.1 * (self._arm_cmd.Eval(context)[:n] - old[16])
        new[17] = (q - old[16]) / self.PERIOD
        new[16] = q
        new[18] = self._grip.Eval(context)
        # The retrieval sortie: counted on each rising edge of unload.
        unload = self._sortie.Eval(context)
        new[24] = old[24] + ((unload > 0.5) & (old[25] < 0.5))
        new[25] = unload
        sortie = np.minimum(new[24], self._last).astype(int)
        cx, cy = self._cx[sortie, self._cols], self._cy[sortie, self._cols]
        dx, dy = xn[8] - cx, xn[10] - cy
        seen = (self._cam.Eval(context) > 0.5) & (
            dx * dx + dy * dy < self.VIEW * self.VIEW)
        new[19], new[20], new[21] = cx, cy, 0.0
        new[22] = np.where(seen, 1.0, 0.0)
        new[23] = np.where(seen, 0.05, math.inf)
        discrete_state.get_mutable_vector(self._x).SetFromVector(new.ravel())


class ScriptedSignals(LeafSystem):
    """Time functions of the samples ``samples``: for each name,
    ``fn(t, s)`` (a ``size`` vector) of sample index s, on output port
    ``name`` (size n, component-major; n = len(samples)).

    .. pydrake_system::

        name: ScriptedSignals
        output_ports:
        - <name> (one per signal)
    """

    def __init__(self, signals: dict, samples):
        super().__init__()
        samples = list(samples)
        for name, (size, fn) in signals.items():
            self.DeclareVectorOutputPort(
                name, size * len(samples),
                lambda c, o, fn=fn, size=size: o.SetFromVector(np.stack(
                    [np.asarray(fn(c.get_time(), s), float).reshape(size)
                     for s in samples], axis=1).ravel()),
                prerequisites_of_calc={self.time_ticket()})


__all__ = ["CAPSULES", "ScriptedSignals", "ScriptedVehicles"]
