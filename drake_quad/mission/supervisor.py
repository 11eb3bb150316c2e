"""The hybrid supervisor of thesis Chapter 5 (Figs 5.1-5.3) as a Drake system.

Fig 5.1 splits the hybrid system into plant, *state monitor*, *decision block*
(the finite-state automaton) and control system. :class:`Supervisor` is the
state monitor (a low-pass filter of the measured state, so that guards do not
chatter on the sigma_z = 0.14 m altitude noise) and the decision block: a
periodic unrestricted update checks the guards of the current mode, each with a
dwell time (the switched-system dwell-time argument of 5.2: a switch happens
only after the transients of the previous mode have died out) and a timeout,
and emits set-points and reference profiles for the control system:

- position transfers are quintic (minimum-jerk) segments with value, rate and
  acceleration, so the 18-entry reference the controllers take is smooth;
- descents (landing at base and the landing over the capsule) follow the
  landing profile of Eq 4.85 under the landing ADRC (b0 = G, Section 4.3.3);
- alignment over the capsule uses the vision set-points (5.4.5);
- if the capsule is not found, the supervisor climbs to widen the view, flies
  a search pattern around the stored point, retries a bounded number of times
  and then aborts to base (5.4.5 mentions the climb and a loiter mode).

Several survey points (a spread, beyond the thesis: 1.4 lists "multiple
sensor deployments at single mission") are flown as one sortie per capsule,
because the hand holds one capsule: deployment sorties (load at base, fly to
the point, release, return, land) for every point in the planned order, then
retrieval sorties (fly to the stored point, find, land on, grasp, return,
land, unload) in the same order. Between sorties the vehicle rests at base
(ON_GROUND) while the ``reload`` / ``unload`` outputs are high.

Every transition is logged with its time and reason in the abstract state
(:meth:`Supervisor.transition_log`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_quad.control.landing_profile import (
    LandingProfileParams, landing_profile)
from drake_quad.mission.modes import (
    CAMERA_MODES, CONTROLLER_OF_MODE, ControllerMode, Mode, TERMINAL_MODES)
from drake_quad.plants.parameters import QuadrotorParams, _check

GRAVITY = QuadrotorParams().gravity  # [m/s^2]

_LOCKED_MODES = (Mode.DESCEND, Mode.TOUCHDOWN, Mode.EXTEND_ARM, Mode.GRASP)
# Modes in which a started flare keeps the thrust ceiling.
_FLARE_MODES = (Mode.LAND, Mode.DESCEND, Mode.TOUCHDOWN, Mode.EXTEND_ARM,
                Mode.GRASP, Mode.RETRACT)

# Reference layout (the controller contract): channels (phi, theta, psi, z,
# x, y) x (value, rate, acceleration), channel-major.
_PSI, _Z, _X, _Y = 6, 9, 12, 15


def landing_gamma(alpha: float, final_height: float) -> float:
    """gamma of Eq 4.85 that makes the profile end at ``final_height``:
    alpha gamma / (1 + gamma) = h_f."""
    if not 0.0 < final_height < alpha:
        raise ValueError(
            f"landing final_height = {final_height!r} must lie in (0, alpha = "
            f"{alpha!r}) m")
    return final_height / (alpha - final_height)


def quintic(p0, p1, t: float, T: float):
    """Minimum-jerk transfer p0 -> p1 over [0, T]: (value, rate, acceleration)."""
    p0 = np.asarray(p0, float)
    p1 = np.asarray(p1, float)
    if T <= 0.0 or t >= T:
        return p1.copy(), np.zeros_like(p1), np.zeros_like(p1)
    s = max(t, 0.0) / T
    a = 10 * s**3 - 15 * s**4 + 6 * s**5
    ad = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
    add = (60 * s - 180 * s**2 + 120 * s**3) / (T * T)
    d = p1 - p0
    return p0 + a * d, ad * d, add * d


@dataclass(frozen=True, kw_only=True)
class SupervisorParams:
    """Guards, dwell times, timeouts and profile settings (project choices
    unless a thesis number is cited)."""
    # [Hz] rate of the decision block (periodic unrestricted update).
    rate_hz: float = 50.0
    # [s] time constant of the state monitor's low-pass filter.
    monitor_time_constant: float = 0.15
    # [m/s] peak horizontal speed of a quintic transfer (1.875 d / T).
    cruise_speed: float = 2.0
    # [m/s] peak vertical speed of a climb or altitude change.
    climb_speed: float = 1.5
    # [s] shortest transfer.
    min_segment_time: float = 2.0
    # [m/s^2] peak horizontal acceleration of a transfer (5.77 d / T^2):
    # keeps the tilt the position loop asks for small (~6 deg at 1 m/s^2).
    max_acceleration: float = 1.0
    # [m] horizontal / vertical arrival tolerances; [m/s] speed tolerance.
    position_tolerance: float = 0.15
    altitude_tolerance: float = 0.15
    speed_tolerance: float = 0.2
    # [s] an arrival guard must hold this long (dwell time, 5.2).
    arrive_dwell: float = 1.0
    # [s] a transfer that has not arrived this long after its planned end
    # aborts the mission.
    segment_timeout_margin: float = 15.0
    # [s] IDLE -> TAKEOFF delay; rest on the ground between the two phases.
    start_delay: float = 0.5
    ground_dwell: float = 2.0
    # [s] hover at the release height before opening the fingers (5.2.1).
    hover_dwell: float = 2.0
    # [s] fingers open (5.2.1).
    release_dwell: float = 1.0
    # [m] release gate (beyond 5.2.1, which opens the fingers after the
    # hover dwell wherever the vehicle is): after the dwell the fingers
    # open only when the predicted impact point p + v sqrt(2 z/g) (drag-free
    # fall from the vehicle's filtered position p and velocity v) is within
    # this distance of the survey point, so a gust cannot throw the
    # capsule off the point.
    release_tolerance: float = 0.02
    # [s] no release window this long after the dwell: abort (the capsule
    # stays on board).
    release_timeout: float = 20.0
    # [s] hover with the camera on before searching (5.2.2, 5.4.5).
    camera_timeout: float = 3.0
    # [s] a detection younger than this is fresh (alignment set-points).
    fresh_age: float = 0.5
    # [s] fresh detections must persist this long to count as "found".
    detection_dwell: float = 0.3
    # [s] older than this while aligning: the target is lost.
    lost_age: float = 2.0
    # [m] horizontal error to the capsule that counts as aligned (5.2.2).
    align_tolerance: float = 0.05
    # [m/s] horizontal speed below which the vehicle counts as steady.
    align_speed: float = 0.1
    # [s] alignment must hold this long; alignment gives up after the timeout.
    align_dwell: float = 1.0
    align_timeout: float = 25.0
    # [m] a new estimate this far from the set-point restarts the transfer.
    align_jump: float = 0.5
    # [s] attitude lock before the descent (5.2.2).
    lock_dwell: float = 1.0
    # [m] above this altitude fresh detections still refine the set-point
    # during the descent.
    refine_min_altitude: float = 0.5
    # [m] climb per search step; ceiling of the search (camera far clip 10 m).
    search_climb: float = 2.0
    search_max_altitude: float = 8.0
    # [m] radius of the search pattern around the stored point; points on it.
    search_radius: float = 1.5
    search_points: int = 4
    # [s] look time at each search position.
    search_look_dwell: float = 1.5
    # [-] bounded retries (search rounds, alignment losses, grasp attempts).
    max_retries: int = 2
    # Eq 4.85 for the descents: beta [1/s], c [-], final height [m] (gamma is
    # computed from it; below the 0.15 m skid height so the skids press on
    # the ground and the thrust drops: the touchdown evidence).
    landing_beta: float = 1.0
    landing_c: float = 5.0
    # 0.05 m, 0.10 m below the skids' 0.15 m: the PD pulls the last 5 cm
    # down at k1 x 0.1 m instead of hanging in ground effect, where the
    # plant gives x and y only the bare thrust (half the weight at G = 2);
    # a final height of 0.10 m left one light-Dryden landing in 300
    # drifting 0.44 m there.
    landing_final_height: float = 0.05
    # [s] a descent that has not touched down this long after the profile's
    # knee (c / beta) aborts.
    descend_timeout_margin: float = 12.0
    # Touchdown: filtered altitude [m] below, filtered vertical speed [m/s]
    # below, applied thrust U1 [N] below (ground carries weight), for a dwell.
    touchdown_altitude: float = 0.20
    touchdown_speed: float = 0.15
    touchdown_thrust: float = 14.0
    touchdown_dwell: float = 0.5
    # Flare (the end of a descent): below flare_altitude [m] (filtered) the
    # thrust ceiling falls from the applied U1 to flare_floor [N] over
    # flare_time [s] and stays there on the ground until the lift-off. With
    # sigma_z = 0.14 m the landing ADRC's b0 = G(z measured) jumps between
    # 1.3 and the cap 2 below 0.3 m, which kept the vehicle bouncing between
    # 0.15 and 0.3 m for seconds; the ceiling stops the upward pushes.
    # flare_time 0 disables the flare (the mission scenario does so for the
    # imu_aided landing controller, mission.scenario.supervisor_params).
    flare_altitude: float = 0.25
    flare_time: float = 1.0
    flare_floor: float = 5.0
    # [m/s] the flare starts only below this filtered vertical speed (1e4:
    # on altitude alone). With imu_aided the flare is a spool-down on
    # contact instead (mission.scenario.supervisor_params): below 0.18 m
    # (3 cm above the skids' height) and 0.15 m/s. On the ground the
    # position and attitude ESOs estimate the skids' friction and levelling
    # moment as disturbances and wind the roll/pitch torques up; the rotors
    # then keep U1 near 0.4 m g, above the touchdown evidence, and the
    # descent times out over the capsule (5 of 60 light-Dryden missions).
    flare_max_speed: float = 1e4
    # [s] settle on the ground before extending the arm.
    settle_time: float = 0.5
    # [m] arm stroke for the grasp (Section 6.4.4 extends 0.10 m), tolerance;
    # [s] arm dwell and timeout.
    arm_extend_stroke: float = 0.10
    arm_tolerance: float = 0.01
    arm_dwell: float = 0.3
    arm_timeout: float = 5.0
    # [m] zone of reach radius zeta (Eq 5.1, 0.12 m).
    reach_radius: float = 0.12
    # [s] the ZOR check accepts a capsule estimate this old at most, and only
    # one taken during the current approach (the camera, below the hand, is
    # blind once landed: the last fix comes from the final descent).
    grasp_max_age: float = 15.0
    # [s] fingers closing.
    grasp_dwell: float = 0.5
    # [m] lift-off target above the skid height; altitude above the skid height
    # at which the capsule counts as lifted; [s] lift-off timeout.
    liftoff_height: float = 1.0
    liftoff_clear: float = 0.5
    liftoff_timeout: float = 10.0
    # [m] skid height (Fig 4.2, 0.15 m): body altitude when landed.
    skid_height: float = 0.15
    # [m] fault injection: (dx, dy) added to the descent set-point over the
    # capsule (0, 0 = no fault).
    descent_offset: tuple = (0.0, 0.0)

    def __post_init__(self):
        owner = "SupervisorParams"
        if len(self.descent_offset) != 2 or not all(
                math.isfinite(float(v)) and abs(v) < 100
                for v in self.descent_offset):
            raise ValueError(f"{owner}.descent_offset = "
                             f"{self.descent_offset!r}; must be (dx, dy) m")
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name == "descent_offset":
                continue
            if f.name in ("search_points", "max_retries"):
                if isinstance(v, bool) or not isinstance(v, int) or not (
                        (1 if f.name == "search_points" else 0) <= v <= 32):
                    raise ValueError(
                        f"{owner}.{f.name} = {v!r}; allowed: an integer in "
                        f"[{1 if f.name == 'search_points' else 0}, 32]")
                continue
            _check(owner, f.name, v, lo=0.0, hi=1e4)
        for name in ("rate_hz", "monitor_time_constant", "cruise_speed",
                     "climb_speed", "min_segment_time", "landing_beta",
                     "max_acceleration",
                     "reach_radius", "skid_height", "fresh_age",
                     "release_tolerance"):
            _check(owner, name, getattr(self, name), lo=0.0, lo_open=True,
                   hi=1e4)
        if self.landing_final_height >= self.skid_height + 0.1:
            raise ValueError(
                f"{owner}.landing_final_height = {self.landing_final_height!r}"
                f" m; allowed range: [0, skid_height + 0.1) m")


@dataclass(frozen=True, kw_only=True)
class MissionPlan:
    """What the state monitor stores before the mission: the base, the survey
    points in visiting order (deployment) and the stored points the vehicle
    believes the capsules are at (retrieval; the true positions differ by the
    position error epsilon of 5.2.2 and by the capsule's fall)."""
    # [m] base (take-off and landing) position (x, y).
    base_xy: tuple = (0.0, 0.0)
    # [m] survey points (x, y) to deploy at, in visiting order.
    deploy_points: tuple = ((5.0, 5.0),)
    # [m] stored points (x*, y*) to retrieve from, in visiting order.
    retrieve_points: tuple = ((5.0, 5.0),)
    # [m] cruise (and camera search) altitude (Section 6.2: z = 5 m).
    cruise_altitude: float = 5.0
    # [m] release height h of 5.2.1.
    release_height: float = 3.0
    # [rad] yaw held through the mission.
    yaw: float = 0.0

    def __post_init__(self):
        for name in ("deploy_points", "retrieve_points"):
            for i, p in enumerate(getattr(self, name)):
                if len(p) != 2 or not all(math.isfinite(float(v)) for v in p):
                    raise ValueError(
                        f"MissionPlan.{name}[{i}] = {p!r}; must be 2 finite "
                        "numbers (x, y) [m]")
        if len(self.base_xy) != 2:
            raise ValueError(f"MissionPlan.base_xy = {self.base_xy!r}; must "
                             "be (x, y) [m]")
        _check("MissionPlan", "cruise_altitude", self.cruise_altitude,
               lo=0.5, hi=9.0)
        _check("MissionPlan", "release_height", self.release_height,
               lo=0.3, hi=9.0)
        _check("MissionPlan", "yaw", self.yaw, lo=-math.pi, hi=math.pi)


@dataclass
class _State:
    """The supervisor's abstract state (kept small; Drake copies it)."""
    mode: int = int(Mode.IDLE)
    t_enter: float = 0.0
    since: float | None = None          # when the current guard became true
    phase: str = "deploy"               # "deploy" | "retrieve"
    index: int = 0                      # point index in the phase
    retries: int = 0
    search_index: int = 0
    aborting: bool = False
    approach_start: float = math.inf    # when the current alignment began
    abort_reason: str = ""
    # Segment: p0 -> p1 (x, y, z) from t0 over T; landing: alpha, t0.
    p0: tuple = (0.0, 0.0, 0.15)
    p1: tuple = (0.0, 0.0, 0.15)
    t0: float = 0.0
    T: float = 0.0
    landing: object = None              # LandingProfileParams or None
    # State monitor: filtered state (12) or None before the first sample.
    xf: tuple | None = None
    # Latest capsule estimate from vision: (x, y, t_detection) or None.
    cap: tuple | None = None
    # Flare: (start time, U1 at the start) or None.
    flare: tuple | None = None
    log: tuple = ()                     # ((t, from, to, reason), ...)
    events: tuple = ()                  # ((t, kind, dict), ...)

    def __deepcopy__(self, memo):
        # Every field is immutable (numbers, strings, tuples, frozen
        # dataclasses) and never mutated in place, and event payload dicts
        # are never changed after creation: a shallow copy is a deep copy.
        return dataclasses.replace(self)


class Supervisor(LeafSystem):
    """The decision block and state monitor of Fig 5.1 (FSA of Fig 5.3).

    .. pydrake_system::

        name: Supervisor
        input_ports:
        - state
        - U (optional)
        - capsule_position_W (optional)
        - capsule_valid (optional)
        - capsule_age (optional)
        - arm_state (optional)
        - holding (optional)
        output_ports:
        - reference
        - controller_mode
        - camera_enabled
        - arm_command
        - gripper_command
        - release
        - thrust_limit
        - reload
        - unload
        - mode

    Inputs:

    - ``state`` (12, thesis order): measured or estimated vehicle state; the
      state monitor low-pass filters it and every guard reads the filter.
    - ``U`` (4): the applied inputs; U1 below ``touchdown_thrust`` is the
      ground-contact evidence of the touchdown guard. Disconnected: the
      touchdown guard uses altitude and vertical speed only.
    - ``capsule_position_W`` (3), ``capsule_valid`` (1), ``capsule_age`` (1,
      s): the vision fix (CapsuleVision). Disconnected: never found.
    - ``arm_state`` (2: stroke [m], rate [m/s]). Disconnected: the arm counts
      as arrived after ``arm_dwell``.
    - ``holding`` (1): the hand's proximity sensor (1 = a capsule in the
      closed hand). Disconnected: a grasp that passed the ZOR check counts as
      successful.

    Outputs (none is direct feedthrough; all follow the abstract state and
    time):

    - ``reference`` (18): (phi, theta, psi, z, x, y) x (value, rate,
      acceleration), channel-major; phi/theta are zero (the position loop
      sets them).
    - ``controller_mode`` (1): a :class:`ControllerMode` code.
    - ``camera_enabled`` (1): 1 while the camera must render (5.2.2).
    - ``arm_command`` (2: m, m/s): stroke set-point (q_r, q_r') for the arm
      PD (Eq 4.100).
    - ``gripper_command`` (1): 1 = fingers closed, 0 = open.
    - ``release`` (1): 1 while releasing a capsule (5.2.1).
    - ``thrust_limit`` (1, N): ceiling on the applied U1 during the flare
      at the end of a descent (see ``SupervisorParams.flare_*``), inf
      otherwise.
    - ``reload`` (1): 1 while resting at base before a deployment sortie
      (the next capsule goes into the hand).
    - ``unload`` (1): 1 while resting at base after a retrieval sortie (the
      retrieved capsule goes to the rack; also in DONE and ABORTED).
    - ``mode`` (1): the :class:`Mode` value.
    """

    def __init__(self, *, plan: MissionPlan = MissionPlan(),
                 params: SupervisorParams = SupervisorParams()):
        super().__init__()
        if not isinstance(plan, MissionPlan):
            raise ValueError("Supervisor: plan must be a MissionPlan")
        if not isinstance(params, SupervisorParams):
            raise ValueError("Supervisor: params must be SupervisorParams")
        self.plan = plan
        self.params = params
        self._period = 1.0 / params.rate_hz
        self._alpha_f = 1.0 - math.exp(-self._period
                                       / params.monitor_time_constant)
        self._state_port = self.DeclareVectorInputPort("state", 12)
        self._U_port = self.DeclareVectorInputPort("U", 4)
        self._cap_p_port = self.DeclareVectorInputPort("capsule_position_W", 3)
        self._cap_valid_port = self.DeclareVectorInputPort("capsule_valid", 1)
        self._cap_age_port = self.DeclareVectorInputPort("capsule_age", 1)
        self._arm_port = self.DeclareVectorInputPort("arm_state", 2)
        self._holding_port = self.DeclareVectorInputPort("holding", 1)

        s0 = _State(p0=(*plan.base_xy, params.skid_height),
                    p1=(*plan.base_xy, params.skid_height),
                    phase="deploy" if plan.deploy_points else "retrieve")
        self._s_index = self.DeclareAbstractState(AbstractValue.Make(s0))
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            self._period, 0.0, self._update)

        deps = {self.abstract_state_ticket(self._s_index), self.time_ticket()}
        self.DeclareVectorOutputPort("reference", 18, self._calc_reference,
                                     prerequisites_of_calc=deps)
        sdep = {self.abstract_state_ticket(self._s_index)}
        self.DeclareVectorOutputPort("arm_command", 2, self._calc_arm,
                                     prerequisites_of_calc=sdep)
        for name, fn in (("controller_mode", self._calc_controller_mode),
                         ("camera_enabled", self._calc_camera),

                         ("gripper_command", self._calc_gripper),
                         ("release", self._calc_release),
                         ("thrust_limit", self._calc_thrust_limit),
                         ("reload", self._calc_reload),
                         ("unload", self._calc_unload),
                         ("mode", self._calc_mode)):
            self.DeclareVectorOutputPort(
                name, 1, fn, prerequisites_of_calc=(
                    deps if name == "thrust_limit" else sdep))

    # ------------------------------------------------------------ accessors
    def supervisor_state(self, context) -> _State:
        return context.get_abstract_state(self._s_index).get_value()

    def get_mode(self, context) -> Mode:
        return Mode(self.supervisor_state(context).mode)

    def transition_log(self, context) -> list[dict]:
        """Every transition: {"t", "from", "to", "reason"} (mode names)."""
        return [dict(t=t, **{"from": Mode(a).name}, to=Mode(b).name,
                     reason=r)
                for (t, a, b, r) in self.supervisor_state(context).log]

    def events(self, context) -> list[dict]:
        """Recorded events (releases, ZOR checks, grasps): {"t", "kind", ...}."""
        return [dict(t=t, kind=k, **d)
                for (t, k, d) in self.supervisor_state(context).events]

    def set_initial_position(self, context, xyz) -> None:
        """Puts the supervisor's segment (its hold point) at ``xyz`` (m)."""
        s = dataclasses.replace(self.supervisor_state(context))
        s.p0 = s.p1 = tuple(float(v) for v in xyz)
        context.SetAbstractState(self._s_index, s)

    # ------------------------------------------------------------ outputs
    def _calc_reference(self, context, output):
        s = self.supervisor_state(context)
        t = context.get_time()
        ref = np.zeros(18)
        ref[_PSI] = self.plan.yaw
        val, rate, acc = quintic(s.p0, s.p1, t - s.t0, s.T)
        ref[_X:_X + 2] = val[0], rate[0]
        ref[_X + 2] = acc[0]
        ref[_Y:_Y + 3] = val[1], rate[1], acc[1]
        if s.landing is not None:
            z, zd, zdd = landing_profile(t, s.landing)  # Eq 4.85
            ref[_Z:_Z + 3] = float(z), float(zd), float(zdd)
        else:
            ref[_Z:_Z + 3] = val[2], rate[2], acc[2]
        output.SetFromVector(ref)

    def _calc_controller_mode(self, context, output):
        output.SetAtIndex(0, float(CONTROLLER_OF_MODE[
            Mode(self.supervisor_state(context).mode)]))

    def _calc_camera(self, context, output):
        mode = Mode(self.supervisor_state(context).mode)
        output.SetAtIndex(0, 1.0 if mode in CAMERA_MODES else 0.0)

    def _calc_arm(self, context, output):
        mode = Mode(self.supervisor_state(context).mode)
        out = (self.params.arm_extend_stroke
               if mode in (Mode.EXTEND_ARM, Mode.GRASP, Mode.LIFT_OFF)
               else 0.0)
        output.SetFromVector([out, 0.0])

    def _calc_gripper(self, context, output):
        mode = Mode(self.supervisor_state(context).mode)
        opened = mode in (Mode.RELEASE, Mode.EXTEND_ARM, Mode.RETRACT)
        output.SetAtIndex(0, 0.0 if opened else 1.0)

    def _calc_release(self, context, output):
        mode = Mode(self.supervisor_state(context).mode)
        output.SetAtIndex(0, 1.0 if mode == Mode.RELEASE else 0.0)

    def thrust_limit(self, s, t) -> float:
        """[N] Ceiling on the applied U1 (inf outside a flare)."""
        if s.flare is None or Mode(s.mode) not in _FLARE_MODES:
            return math.inf
        p = self.params
        t0, u0 = s.flare
        a = min(1.0, max(0.0, (t - t0) / p.flare_time))
        return max(p.flare_floor, u0 + a * (p.flare_floor - u0))

    def _calc_thrust_limit(self, context, output):
        s = self.supervisor_state(context)
        output.SetAtIndex(0, self.thrust_limit(s, context.get_time()))

    def _calc_reload(self, context, output):
        s = self.supervisor_state(context)
        output.SetAtIndex(0, 1.0 if self._reloading(s) else 0.0)

    def _reloading(self, s) -> bool:
        return (Mode(s.mode) == Mode.ON_GROUND and s.phase == "deploy"
                and s.index < len(self.plan.deploy_points))

    def _calc_unload(self, context, output):
        s = self.supervisor_state(context)
        on = Mode(s.mode) in (Mode.ON_GROUND, Mode.DONE, Mode.ABORTED) and \
            s.phase == "retrieve"
        output.SetAtIndex(0, 1.0 if on else 0.0)

    def _calc_mode(self, context, output):
        output.SetAtIndex(0, float(self.supervisor_state(context).mode))

    # ------------------------------------------------------------ update
    def _read_inputs(self, context) -> dict:
        x = self._state_port.Eval(context)
        inputs = {"x": x.tolist()}
        inputs["U1"] = (self._U_port.Eval(context)[0]
                        if self._U_port.HasValue(context) else None)
        if self._cap_valid_port.HasValue(context):
            age = (self._cap_age_port.Eval(context)[0]
                   if self._cap_age_port.HasValue(context) else 0.0)
            inputs["cap_valid"] = bool(
                self._cap_valid_port.Eval(context)[0] > 0.5
                and math.isfinite(age))
            inputs["cap_age"] = age
            inputs["cap_p"] = self._cap_p_port.Eval(context).tolist()
        else:
            inputs["cap_valid"] = False
            inputs["cap_age"] = math.inf
            inputs["cap_p"] = None
        inputs["arm"] = (self._arm_port.Eval(context).tolist()
                         if self._arm_port.HasValue(context) else None)
        inputs["holding"] = (bool(self._holding_port.Eval(context)[0] > 0.5)
                             if self._holding_port.HasValue(context) else None)
        return inputs

    def _update(self, context, state):
        old = self.supervisor_state(context)
        if Mode(old.mode) in TERMINAL_MODES:
            return EventStatus.DidNothing()
        s = dataclasses.replace(old)
        self.step(s, context.get_time(), self._read_inputs(context))
        state.get_mutable_abstract_state(self._s_index).set_value(s)
        return EventStatus.Succeeded()

    # The decision logic works on a plain _State so that it can be tested
    # and read without Drake plumbing.
    def step(self, s: _State, t: float, inputs: dict) -> None:
        p = self.params
        x = inputs["x"]
        if s.xf is None:
            s.xf = tuple(x)
        else:
            a = self._alpha_f
            s.xf = tuple(f + a * (v - f) for f, v in zip(s.xf, x))
        # Vision: remember the latest fresh fix.
        fresh = inputs["cap_valid"] and inputs["cap_age"] <= p.fresh_age
        # Below refine_min_altitude on the final approach the cap fills the
        # near field, where a few cm of altitude error scale the projected
        # position: those fixes neither move the set-point nor the ZOR check.
        if fresh and Mode(s.mode) in _LOCKED_MODES and \
                s.xf[6] < p.refine_min_altitude:
            fresh = False
        if fresh:
            cx, cy = inputs["cap_p"][0], inputs["cap_p"][1]
            s.cap = (cx, cy, t - inputs["cap_age"])
        mode = Mode(s.mode)
        if mode in (Mode.LAND, Mode.DESCEND) and s.flare is None and \
                p.flare_time > 0.0 and s.xf[6] < p.flare_altitude and \
                abs(s.xf[7]) < p.flare_max_speed:
            u1 = inputs["U1"] if inputs["U1"] is not None else p.flare_floor
            s.flare = (t, max(float(u1), p.flare_floor))
            self._event(s, t, "flare", index=s.index, z=s.xf[6], U1=u1)
        elif mode not in _FLARE_MODES:
            s.flare = None
        handler = getattr(self, f"_mode_{mode.name.lower()}")
        handler(s, t, inputs, fresh)

    # ---- helpers
    def _pos(self, s):
        xf = s.xf
        return xf[8], xf[10], xf[6]

    def _vel(self, s):
        xf = s.xf
        return xf[9], xf[11], xf[7]

    def _go(self, s, t, mode: Mode, reason: str) -> None:
        s.log = s.log + ((t, s.mode, int(mode), reason),)
        s.mode = int(mode)
        s.t_enter = t
        s.since = None

    def _event(self, s, t, kind: str, **data) -> None:
        s.events = s.events + ((t, kind, data),)

    def _segment(self, s, t, target, *, from_current=False) -> None:
        """A quintic transfer from the current set-point (or the filtered
        position) to ``target`` (x, y, z)."""
        p = self.params
        if s.landing is not None or from_current:
            x, y, z = self._pos(s)
            start = (x, y, z) if from_current else (s.p1[0], s.p1[1], z)
        else:
            val, _, _ = quintic(s.p0, s.p1, t - s.t0, s.T)
            start = tuple(val)
        s.landing = None
        dh = math.hypot(target[0] - start[0], target[1] - start[1])
        dz = abs(target[2] - start[2])
        # Quintic peak speed = 1.875 d / T.
        T = max(p.min_segment_time, 1.875 * dh / p.cruise_speed,
                1.875 * dz / p.climb_speed,
                math.sqrt(5.7735 * dh / p.max_acceleration),
                math.sqrt(5.7735 * dz / p.max_acceleration))
        s.p0, s.p1, s.t0, s.T = tuple(start), tuple(target), t, T

    def _start_landing(self, s, t) -> None:
        p = self.params
        val, _, _ = quintic(s.p0, s.p1, t - s.t0, s.T)
        alpha = float(val[2])
        s.p0 = s.p1 = (float(val[0]), float(val[1]), p.landing_final_height)
        s.t0, s.T = t, 0.0
        s.landing = LandingProfileParams(
            alpha=alpha, beta=p.landing_beta, c=p.landing_c,
            gamma=landing_gamma(alpha, p.landing_final_height), start_time=t)

    def _dwell(self, s, t, condition: bool, dwell: float) -> bool:
        """True once ``condition`` has held continuously for ``dwell`` s."""
        if not condition:
            s.since = None
            return False
        if s.since is None:
            s.since = t
        return t - s.since >= dwell - 1e-9

    def _arrived(self, s, t, *, check_xy=True, check_z=True) -> bool:
        p = self.params
        x, y, z = self._pos(s)
        vx, vy, vz = self._vel(s)
        ok = t - s.t0 >= s.T
        if check_xy:
            ok = ok and math.hypot(x - s.p1[0], y - s.p1[1]) \
                < p.position_tolerance
            ok = ok and math.hypot(vx, vy) < p.speed_tolerance
        if check_z:
            ok = ok and abs(z - s.p1[2]) < p.altitude_tolerance \
                and abs(vz) < p.speed_tolerance
        return self._dwell(s, t, ok, p.arrive_dwell)

    def _segment_timed_out(self, s, t) -> bool:
        return t - s.t0 > s.T + self.params.segment_timeout_margin

    def _points(self, s):
        return (self.plan.deploy_points if s.phase == "deploy"
                else self.plan.retrieve_points)

    def _abort(self, s, t, reason: str) -> None:
        s.aborting = True
        s.abort_reason = reason
        self._event(s, t, "abort", reason=reason, phase=s.phase,
                    index=s.index)
        on_ground = Mode(s.mode) in (Mode.TOUCHDOWN, Mode.EXTEND_ARM,
                                     Mode.GRASP, Mode.RETRACT)
        if on_ground:
            self._go(s, t, Mode.RETRACT, f"abort: {reason}")
        else:
            self._return_to_base(s, t, f"abort: {reason}")

    def _return_to_base(self, s, t, reason):
        bx, by = self.plan.base_xy
        z = max(self.plan.cruise_altitude, self._pos(s)[2])
        self._segment(s, t, (bx, by, z))
        self._go(s, t, Mode.RETURN_TO_BASE, reason)

    def _touchdown(self, s, t, inputs) -> bool:
        p = self.params
        z = self._pos(s)[2]
        vz = self._vel(s)[2]
        ok = z < p.touchdown_altitude and abs(vz) < p.touchdown_speed
        if inputs["U1"] is not None:
            ok = ok and inputs["U1"] < p.touchdown_thrust
        return self._dwell(s, t, ok, p.touchdown_dwell)

    def _retry_or_abort(self, s, t, reason: str) -> bool:
        """Counts a retry; aborts when the retries are used up (True)."""
        s.retries += 1
        self._event(s, t, "retry", reason=reason, retries=s.retries,
                    index=s.index)
        if s.retries > self.params.max_retries:
            self._abort(s, t, f"{reason}; {self.params.max_retries} retries "
                              "used up")
            return True
        return False

    def _start_search_climb(self, s, t, reason, xy=None):
        p = self.params
        x, y, z = s.p1
        if xy is not None:
            x, y = xy
        z_new = min(max(self._pos(s)[2], z) + p.search_climb,
                    p.search_max_altitude)
        self._segment(s, t, (x, y, z_new))
        self._go(s, t, Mode.SEARCH_CLIMB, reason)

    def _start_align(self, s, t, reason):
        s.approach_start = t
        cx, cy, _ = s.cap
        self._segment(s, t, (cx, cy, s.p1[2]))
        self._go(s, t, Mode.ALIGN, reason)

    # ---- modes (one handler per Mode, named _mode_<name>)
    def _mode_idle(self, s, t, inputs, fresh):
        if t - s.t_enter >= self.params.start_delay:
            self._takeoff(s, t, "start")

    def _takeoff(self, s, t, reason):
        x, y, _ = self._pos(s)
        s.p1 = (x, y, self._pos(s)[2])
        self._segment(s, t, (x, y, self.plan.cruise_altitude),
                      from_current=True)
        self._go(s, t, Mode.TAKEOFF, reason)

    def _mode_takeoff(self, s, t, inputs, fresh):
        if self._arrived(s, t, check_xy=False):
            if s.aborting:
                self._return_to_base(s, t, "climbed; aborting to base")
            elif s.phase == "deploy":
                self._fly_to_survey(s, t, "cruise altitude reached")
            else:
                self._fly_to_stored(s, t, "cruise altitude reached")
        elif self._segment_timed_out(s, t):
            self._abort(s, t, "take-off timeout")

    def _fly_to_survey(self, s, t, reason):
        px, py = self.plan.deploy_points[s.index]
        self._segment(s, t, (px, py, self.plan.cruise_altitude))
        self._go(s, t, Mode.FLY_TO_SURVEY, f"{reason}; survey point "
                 f"{s.index} at ({px:.2f}, {py:.2f})")

    def _mode_fly_to_survey(self, s, t, inputs, fresh):
        if self._arrived(s, t):
            px, py, _ = s.p1
            self._segment(s, t, (px, py, self.plan.release_height))
            self._go(s, t, Mode.ALTITUDE_ADJUST,
                     "at the survey point (location mode true)")
        elif self._segment_timed_out(s, t):
            self._abort(s, t, "fly-to-survey timeout")

    def _mode_altitude_adjust(self, s, t, inputs, fresh):
        if self._arrived(s, t):
            self._go(s, t, Mode.HOVER_RELEASE,
                     f"at the release height h = {self.plan.release_height}")
        elif self._segment_timed_out(s, t):
            self._abort(s, t, "altitude-adjust timeout")

    def predicted_impact(self, s):
        """(x, y) where a capsule released now would land (drag-free fall
        from the filtered position with the filtered velocity)."""
        x, y, z = self._pos(s)
        vx, vy, _ = self._vel(s)
        t_fall = math.sqrt(2.0 * max(z, 0.0) / GRAVITY)
        return x + vx * t_fall, y + vy * t_fall

    def _mode_hover_release(self, s, t, inputs, fresh):
        p = self.params
        if t - s.t_enter < p.hover_dwell:
            return
        px, py = self.plan.deploy_points[s.index]
        ix, iy = self.predicted_impact(s)
        miss = math.hypot(ix - px, iy - py)
        if miss <= p.release_tolerance:
            x, y, z = self._pos(s)
            self._event(s, t, "release", index=s.index, x=x, y=y, z=z,
                        predicted_impact_error=miss)
            self._go(s, t, Mode.RELEASE, f"hover dwell elapsed; predicted "
                     f"impact {miss:.3f} m from the survey point")
        elif t - s.t_enter >= p.hover_dwell + p.release_timeout:
            self._abort(s, t, f"no release window in {p.release_timeout} s "
                        f"(predicted impact {miss:.3f} m off)")

    def _mode_release(self, s, t, inputs, fresh):
        if t - s.t_enter >= self.params.release_dwell:
            x, y, _ = s.p1
            self._segment(s, t, (x, y, self.plan.cruise_altitude))
            self._go(s, t, Mode.CLIMB, "capsule released")

    def _mode_climb(self, s, t, inputs, fresh):
        if self._arrived(s, t, check_xy=False):
            if s.aborting:
                self._return_to_base(s, t, "climbed; aborting to base")
                return
            s.index += 1
            s.retries = 0
            # One capsule per sortie: back to base after every point.
            done = s.index >= len(self._points(s))
            self._return_to_base(s, t, f"{s.phase} phase complete" if done
                                 else f"{s.phase} sortie {s.index} of "
                                 f"{len(self._points(s))} complete")
        elif self._segment_timed_out(s, t):
            self._abort(s, t, "climb timeout")

    def _mode_return_to_base(self, s, t, inputs, fresh):
        if self._arrived(s, t):
            self._start_landing(s, t)
            self._go(s, t, Mode.LAND, "at base; landing along Eq 4.85")
        elif self._segment_timed_out(s, t):
            # Nothing safer to do than land where we are.
            self._start_landing(s, t)
            self._go(s, t, Mode.LAND, "return timeout; landing in place")

    def _landing_timed_out(self, s, t) -> bool:
        p = self.params
        return (t - s.landing.start_time > p.landing_c / p.landing_beta
                + p.descend_timeout_margin)

    def _mode_land(self, s, t, inputs, fresh):
        touched = self._touchdown(s, t, inputs)
        if touched or self._landing_timed_out(s, t):
            reason = "touchdown" if touched else "landing timeout"
            x, y, z = self._pos(s)
            s.p0 = s.p1 = (x, y, self.params.landing_final_height)
            more = s.index < len(self._points(s))
            if s.aborting:
                self._go(s, t, Mode.ABORTED,
                         f"{reason} at base; aborted: {s.abort_reason}")
            elif s.phase == "deploy" and more:
                self._go(s, t, Mode.ON_GROUND,
                         f"{reason} at base; loading capsule {s.index}")
            elif s.phase == "deploy" and self.plan.retrieve_points:
                self._go(s, t, Mode.ON_GROUND,
                         f"{reason} at base; deployment complete")
            elif s.phase == "retrieve" and more:
                self._go(s, t, Mode.ON_GROUND,
                         f"{reason} at base; unloading capsule "
                         f"{s.index - 1}")
            else:
                self._go(s, t, Mode.DONE, f"{reason} at base; mission "
                         "complete")

    def _mode_on_ground(self, s, t, inputs, fresh):
        if t - s.t_enter >= self.params.ground_dwell:
            s.landing = None
            if s.index < len(self._points(s)):
                self._takeoff(s, t, f"{s.phase} sortie {s.index + 1} of "
                              f"{len(self._points(s))}")
            else:
                s.phase, s.index, s.retries = "retrieve", 0, 0
                self._takeoff(s, t, "retrieval phase")

    def _fly_to_stored(self, s, t, reason):
        px, py = self.plan.retrieve_points[s.index]
        s.search_index, s.cap = 0, None
        self._segment(s, t, (px, py, self.plan.cruise_altitude))
        self._go(s, t, Mode.FLY_TO_STORED, f"{reason}; stored point "
                 f"{s.index} at ({px:.2f}, {py:.2f})")

    def _mode_fly_to_stored(self, s, t, inputs, fresh):
        if self._arrived(s, t):
            self._go(s, t, Mode.HOVER_CAMERA, "at the stored point; camera on")
        elif self._segment_timed_out(s, t):
            self._abort(s, t, "fly-to-stored timeout")

    def _found(self, s, t, fresh) -> bool:
        return self._dwell(s, t, fresh, self.params.detection_dwell)

    def _mode_hover_camera(self, s, t, inputs, fresh):
        if self._found(s, t, fresh):
            self._start_align(s, t, "capsule detected")
        elif t - s.t_enter >= self.params.camera_timeout:
            self._start_search_climb(s, t, "capsule not in view; climbing "
                                     "to widen the view")

    def _mode_search_climb(self, s, t, inputs, fresh):
        if self._found(s, t, fresh):
            self._start_align(s, t, "capsule detected while climbing")
        elif t - s.t0 >= s.T + self.params.search_look_dwell:
            s.search_index = 0
            self._search_waypoint(s, t, "not found after the climb; "
                                  "searching around the stored point")

    def _search_waypoint(self, s, t, reason):
        p = self.params
        cx, cy = self.plan.retrieve_points[s.index]
        k = s.search_index
        ang = 2.0 * math.pi * k / p.search_points
        wx = cx + p.search_radius * math.cos(ang)
        wy = cy + p.search_radius * math.sin(ang)
        self._segment(s, t, (wx, wy, s.p1[2]))
        self._go(s, t, Mode.SEARCH_PATTERN,
                 f"{reason} (waypoint {k + 1}/{p.search_points})")

    def _mode_search_pattern(self, s, t, inputs, fresh):
        p = self.params
        if self._found(s, t, fresh):
            self._start_align(s, t, "capsule detected in the search pattern")
            return
        if t - s.t0 >= s.T + p.search_look_dwell:
            s.search_index += 1
            if s.search_index < p.search_points:
                self._search_waypoint(s, t, "next search waypoint")
            elif not self._retry_or_abort(s, t, "capsule not found"):
                self._start_search_climb(
                    s, t, "search round done; climbing again",
                    xy=self.plan.retrieve_points[s.index])

    def _mode_align(self, s, t, inputs, fresh):
        p = self.params
        if fresh:
            cx, cy, _ = s.cap
            if math.hypot(cx - s.p1[0], cy - s.p1[1]) > p.align_jump:
                self._segment(s, t, (cx, cy, s.p1[2]))
            else:  # small refinement: move the end of the transfer
                s.p1 = (cx, cy, s.p1[2])
        age = t - s.cap[2] if s.cap is not None else math.inf
        if age > p.lost_age or t - s.t_enter > p.align_timeout:
            why = ("target lost while aligning" if age > p.lost_age
                   else "alignment timeout")
            if not self._retry_or_abort(s, t, why):
                self._start_search_climb(s, t, why)
            return
        x, y, _ = self._pos(s)
        vx, vy, _ = self._vel(s)
        err = math.hypot(x - s.cap[0], y - s.cap[1])
        ok = (t - s.t0 >= s.T and err < p.align_tolerance
              and math.hypot(vx, vy) < p.align_speed)
        if self._dwell(s, t, ok, p.align_dwell):
            self._event(s, t, "aligned", index=s.index, error=err,
                        x=s.cap[0], y=s.cap[1])
            s.p0 = s.p1 = (s.cap[0], s.cap[1], s.p1[2])
            s.T = 0.0
            self._go(s, t, Mode.ATTITUDE_LOCK,
                     f"aligned over the capsule (error {err:.3f} m)")

    def _mode_attitude_lock(self, s, t, inputs, fresh):
        if t - s.t_enter >= self.params.lock_dwell:
            self._start_landing(s, t)
            dx, dy = self.params.descent_offset
            s.p0 = s.p1 = (s.p1[0] + dx, s.p1[1] + dy, s.p1[2])
            self._go(s, t, Mode.DESCEND, "attitude locked; descending along "
                     "Eq 4.85 (ADRC, b0 = G)")

    def _mode_descend(self, s, t, inputs, fresh):
        p = self.params
        if fresh and self._pos(s)[2] > p.refine_min_altitude:
            dx, dy = p.descent_offset
            s.p0 = s.p1 = (s.cap[0] + dx, s.cap[1] + dy, s.p1[2])
        if self._touchdown(s, t, inputs):
            x, y, z = self._pos(s)
            self._event(s, t, "touchdown", index=s.index, x=x, y=y, z=z)
            self._go(s, t, Mode.TOUCHDOWN, "touchdown (altitude, vertical "
                     "speed and thrust evidence)")
        elif self._landing_timed_out(s, t):
            self._abort(s, t, "no touchdown over the capsule")

    def _mode_touchdown(self, s, t, inputs, fresh):
        if t - s.t_enter >= self.params.settle_time:
            self._go(s, t, Mode.EXTEND_ARM, "settled; extending the arm")

    def _mode_extend_arm(self, s, t, inputs, fresh):
        p = self.params
        arm = inputs["arm"]
        if arm is None:
            ok = True
        else:
            ok = (abs(arm[0] - p.arm_extend_stroke) < p.arm_tolerance
                  and abs(arm[1]) < 0.05)
        if self._dwell(s, t, ok, p.arm_dwell):
            x, y, _ = self._pos(s)
            if s.cap is None:
                d, age = math.inf, math.inf
            else:
                d = math.hypot(s.cap[0] - x, s.cap[1] - y)
                age = t - s.cap[2]
            # Eq 5.1: x^T Lambda^-1 x <= 1 with Lambda = zeta^2 I (a circle
            # of radius zeta).
            in_zor = d <= p.reach_radius
            is_fresh = (age <= p.grasp_max_age and s.cap is not None
                        and s.cap[2] >= s.approach_start)
            self._event(s, t, "zor_check", index=s.index, distance=d,
                        detection_age=age, in_zone=in_zor, fresh=is_fresh,
                        radius=p.reach_radius)
            if in_zor and is_fresh:
                self._go(s, t, Mode.GRASP, f"capsule in the zone of reach "
                         f"(d = {d:.3f} m <= {p.reach_radius} m); closing")
            else:
                why = (f"capsule outside the zone of reach (d = {d:.3f} m > "
                       f"{p.reach_radius} m)" if not in_zor
                       else f"detection stale ({age:.1f} s)")
                self._event(s, t, "grasp_refused", index=s.index, reason=why)
                if not self._retry_or_abort(s, t, why):
                    self._go(s, t, Mode.RETRACT, why + "; retrying")
        elif t - s.t_enter > p.arm_timeout:
            self._abort(s, t, "arm did not reach its stroke")

    def _mode_grasp(self, s, t, inputs, fresh):
        p = self.params
        if t - s.t_enter < p.grasp_dwell:
            return
        holding = inputs["holding"]
        if holding is None or holding:
            self._event(s, t, "grasp", index=s.index, success=True)
            x, y, z = self._pos(s)
            s.p1 = (x, y, z)
            self._segment(s, t, (x, y, p.skid_height + p.liftoff_height),
                          from_current=True)
            self._go(s, t, Mode.LIFT_OFF, "capsule grasped; lifting off")
        else:
            self._event(s, t, "grasp", index=s.index, success=False)
            if not self._retry_or_abort(s, t, "grasp failed (hand empty)"):
                self._go(s, t, Mode.RETRACT, "grasp failed; retrying")

    def _mode_retract(self, s, t, inputs, fresh):
        p = self.params
        arm = inputs["arm"]
        back = arm is None or abs(arm[0]) < p.arm_tolerance
        if self._dwell(s, t, back, p.arm_dwell) or \
                t - s.t_enter > p.arm_timeout:
            self._takeoff(s, t, "arm retracted; aborting" if s.aborting
                          else "arm retracted; retrying the approach")
            if not s.aborting:
                # Back up to the camera altitude over the same point and look.
                s.cap = None

    def _mode_lift_off(self, s, t, inputs, fresh):
        p = self.params
        holding = inputs["holding"]
        if holding is False:
            self._event(s, t, "capsule_lost", index=s.index)
            self._abort(s, t, "capsule lost during lift-off")
            return
        z = self._pos(s)[2]
        if self._dwell(s, t, z > p.skid_height + p.liftoff_clear, 0.2):
            x, y, _ = s.p1
            self._segment(s, t, (x, y, self.plan.cruise_altitude))
            self._go(s, t, Mode.CLIMB, "lifted off with the capsule")
            self._event(s, t, "lifted", index=s.index)
        elif t - s.t_enter > p.liftoff_timeout:
            self._abort(s, t, "lift-off timeout (ground coupling not broken)")

    def _mode_done(self, s, t, inputs, fresh):
        """DONE is terminal: nothing changes any more."""

    _mode_aborted = _mode_done


__all__ = ["MissionPlan", "Supervisor", "SupervisorParams", "landing_gamma",
           "quintic"]
