"""The closed-loop scenario: a dataclass that IS the YAML format of diagrams/.

Each field has its unit in the comment above it. Angles in the YAML are in
degrees (fields end in ``_deg``); the code converts to radians. Load with
:func:`load_scenario` (strict: a misspelt key or an out-of-range value raises
ValueError naming the field, before any work starts). The scenario is never
mutated by the code that runs it.

(No ``from __future__ import annotations`` here: yaml_load_typed reads the
type hints at run time.)
"""

import dataclasses as dc
import math
import pathlib
import typing

import numpy as np
from pydrake.systems.analysis import SimulatorConfig

from drake_quad.control import gains as g
from drake_quad.plants import (ArmParams, CapsuleParams, GroundParams,
                               PlantConfig, QuadrotorParams)
from drake_quad.plants.state import STATE_NAMES, QuadrotorState
from drake_quad.checks.ranges import (check_choice, check_int,
                                     check_names, check_range, outside,
                                     reroot)
from drake_quad.scenario.deprecated import move_key
from drake_quad.scenario.loading import load_typed
from drake_quad.scenario.sections import NoiseSection, WindSection

CHANNELS = ("phi", "theta", "psi", "z", "x", "y")
CONTROLLER_TYPES = ("backstepping", "adrc")
FIGURE_KINDS = (
    "state",          # a channel: true (and estimated, when any) vs reference
    "velocity",       # a channel's rate: true and estimated
    "input",          # U1..U4 (channel 'U1'..'U4')
    "disturbance",    # ESO total-disturbance estimate vs the true one
    "estimation_error",  # ESO error in a channel and its rate
    "ground_effect",  # G(z) of Eq 3.25 along the run
    "noise_integrator",  # Fig 6.50: noisy signal vs its integral (Eq 4.74)
    "arm_position", "arm_velocity", "arm_input",  # Figs 6.57-6.59
)


@dc.dataclass(kw_only=True)
class PlantSection:
    """Which plant (Section 3.4.3 / 3.6) with which parameters."""
    # "A" (Eq 4.1: quadrotor alone) or "B" (Eq 4.2: quadrotor-manipulator).
    model: str = "B"
    # [-] skid contact with the ground at z = 0 (rests at z = 0.15 m).
    ground_contact: bool = True
    # [-] Plant B: capsule attached at t = 0 (m-bar 2.0 kg) or not (1.8 kg).
    payload_attached: bool = True
    # Overrides of QuadrotorParams fields (Table 6.1), e.g. {Iyy: 0.018}.
    quad: dict[str, float] = dc.field(default_factory=dict)
    # Overrides of ArmParams fields (Table 6.5).
    arm: dict[str, float] = dc.field(default_factory=dict)
    # Overrides of CapsuleParams fields.
    capsule: dict[str, float] = dc.field(default_factory=dict)
    # Overrides of GroundParams fields (skid contact).
    ground: dict[str, float] = dc.field(default_factory=dict)


@dc.dataclass(kw_only=True)
class LandingProfileSection:
    """Eq 4.85: z_L = alpha - alpha / (1 + exp(-beta t + c) + gamma).
    Defaults: profile L1 of Fig 4.3 (ends at 0.150 m, the skid height)."""
    # [m] initial hover height.
    alpha: float = 5.0
    # [1/s] rate of descent.
    beta: float = 5.0
    # [-] delay term (hover time before descent is c/beta).
    c: float = 5.0
    # [-] sets the final height alpha*gamma/(1+gamma).
    gamma: float = 0.031


@dc.dataclass(kw_only=True)
class ReferenceSection:
    """Set-points of Section 6.2 (steps applied at t = 0)."""
    # [m] altitude set-point (Section 6.2: 5 m).
    z: float = 5.0
    # [m] x and y set-points (Section 6.2: 5 m); used by the position loop.
    x: float = 5.0
    y: float = 5.0
    # [deg] roll/pitch set-points (Section 6.2: 5 deg); ignored while the
    # position loop (Eq 4.44-4.45) is on.
    phi_deg: float = 5.0
    theta_deg: float = 5.0
    # [deg] yaw set-point (Section 6.2: 5 deg).
    psi_deg: float = 5.0
    # Landing: the altitude follows Eq 4.85 instead of the z step.
    landing: typing.Optional[LandingProfileSection] = None


@dc.dataclass(kw_only=True)
class ControllerSection:
    """The flight controller (Chapter 4)."""
    # "backstepping" (Section 4.2, Table 6.2) or "adrc" (Section 4.3,
    # Table 6.3; Table 6.4 for landing).
    type: str = "backstepping"
    # [-] position loop of Eq 4.44-4.45 turns x/y errors into roll/pitch
    # set-points.
    position_loop: bool = True
    # [Hz] controller rate (sample and hold); 0 = continuous-time
    # controller. 1 kHz: a real flight controller's rate, and the law is
    # then evaluated once per 1 ms step instead of at every RK3 stage.
    rate: float = 1000.0
    # Overrides of the gains dataclass fields (Tables 6.2-6.4), by name.
    gains: dict[str, float] = dc.field(default_factory=dict)
    # ADRC only: landing mode of Section 4.3.3: the altitude channel uses
    # the noise-modified ESO of Eq 4.75/4.76 (integrated measurement as the
    # fictitious state, Table 6.4 gains) and b0 = G(z) cos(phi)cos(theta)/m.
    landing_eso: bool = False
    # ADRC landing only: overrides of LandingAdrcGains fields (Table 6.4).
    landing_gains: dict[str, float] = dc.field(default_factory=dict)


@dc.dataclass(kw_only=True)
class PayloadEvents:
    """Capsule handling (Section 6.3.3); Plant B."""
    # [s] the capsule is released (payload 1 -> 0) at this time (6.3.3: 5 s);
    # null: never.
    drop_time: typing.Optional[float] = None
    # [s] the capsule is attached (payload 0 -> 1) at this time (6.3.3
    # pick-up: mass 1.8 -> 2 kg after 1 s); null: never.
    attach_time: typing.Optional[float] = None
    # [N] Eq 6.1 breakaway coupling force between ground and capsule, acting
    # downward on the vehicle (6.3.3: 0.98 N); 0: none.
    coupling_force: float = 0.0
    # [s] the coupling force acts for t < coupling_duration (Eq 6.1: 1 s).
    coupling_duration: float = 1.0


@dc.dataclass(kw_only=True)
class ArmSection:
    """The prismatic arm with its PD controller (Section 4.5, Table 6.5)."""
    # [m] end-effector extension set-point (6.4.4: 0.10 m).
    reference: float = 0.10
    # Overrides of the arm PD gains (Table 6.5: kp 1.3, kd 1.1).
    gains: dict[str, float] = dc.field(default_factory=dict)


@dc.dataclass(kw_only=True)
class FigureSpec:
    """One thesis figure that a run of this scenario regenerates."""
    # Thesis figure number, e.g. "6.24".
    number: str = ""
    # One of FIGURE_KINDS.
    kind: str = "state"
    # A channel of CHANNELS, or U1..U4 for kind "input", "" otherwise.
    channel: str = ""
    # The thesis caption.
    title: str = ""
    # File name stem, e.g. "fig6_24_altitude_adrc" (default from number).
    file: str = ""


def _fixed_step_rk3():
    # Fixed-step RK3 at 1 ms: logging is then nearly free (an
    # error-controlled step must also stop at every logger sample), and
    # 1 ms resolves the fastest loop (ESO poles up to ~55 rad/s, skid
    # contact 60 rad/s) with RK3's stability margin.
    return SimulatorConfig(integration_scheme="runge_kutta3",
                           max_step_size=1e-3, use_error_control=False,
                           accuracy=1e-4)


@dc.dataclass(kw_only=True)
class Scenario:
    """A closed-loop experiment of Chapter 6 (one YAML file of diagrams/)."""
    # One line: what the experiment is and its thesis section.
    description: str = ""
    # Thesis section reproduced, e.g. "6.4.1".
    section: str = ""
    # [s] simulated time.
    duration: float = 20.0
    # Random seed (sensor noise); the scenario always fixes it.
    seed: int = 0
    # The integrator (Drake's SimulatorConfig; default fixed-step RK3 at
    # 1 ms).
    simulator: SimulatorConfig = dc.field(default_factory=_fixed_step_rk3)
    # [s] period of the loggers.
    log_period: float = 0.01
    # [state units, angles in rad] initial state by state name; missing
    # states are 0, except z = skid height (the vehicle rests on its skids).
    initial_state: dict[str, float] = dc.field(default_factory=dict)
    plant: PlantSection = dc.field(default_factory=PlantSection)
    controller: ControllerSection = dc.field(default_factory=ControllerSection)
    reference: ReferenceSection = dc.field(default_factory=ReferenceSection)
    # Wind of Eq 3.26 (Plant B); null: none.
    wind: typing.Optional[WindSection] = None
    # Measurement noise (Section 3.5.4); null: none.
    noise: typing.Optional[NoiseSection] = None
    payload: PayloadEvents = dc.field(default_factory=PayloadEvents)
    # The prismatic arm and its PD (Section 6.4.4); null: no arm.
    arm: typing.Optional[ArmSection] = None
    # The thesis figures this scenario regenerates.
    figures: list[FigureSpec] = dc.field(default_factory=list)


# ---------------------------------------------------------------- validation

def _build(path: str, factory, overrides: dict):
    """Constructs a params dataclass with overrides; errors name the path
    (``scenario.plant.quad.mass = ...``, not the dataclass's own)."""
    names = {f.name for f in dc.fields(factory)}
    for key in overrides:
        if key not in names:
            raise ValueError(f"{path}.{key}: unknown field; known fields: "
                             f"{', '.join(sorted(names))}")
    try:
        return factory(**overrides)
    except ValueError as e:
        raise reroot(e, factory.__name__, path) from None


def plant_config(scenario: Scenario):
    """The PlantConfig the scenario describes (validated)."""
    s = scenario.plant
    check_choice("scenario.plant.model", s.model, ("A", "B"))
    quad = _build("scenario.plant.quad", QuadrotorParams, s.quad)
    arm = _build("scenario.plant.arm", ArmParams, s.arm)
    capsule = _build("scenario.plant.capsule", CapsuleParams, s.capsule)
    ground = _build("scenario.plant.ground", GroundParams, s.ground)
    try:
        return PlantConfig(model=s.model, quad=quad, arm=arm, capsule=capsule,
                           ground=ground, ground_contact=s.ground_contact,
                           payload_attached=s.payload_attached)
    except ValueError as e:
        owner = str(e).split(".", 1)[0]
        sub = {"ArmParams": ".arm", "QuadrotorParams": ".quad",
               "CapsuleParams": ".capsule", "GroundParams": ".ground"}
        raise reroot(e, owner, "scenario.plant" + sub.get(owner, "")) \
            from None


def wind_params(scenario: Scenario):
    """WindParams (Eq 3.26) or None."""
    w = scenario.wind
    return None if w is None else w.params("scenario.wind")


def noise_params(scenario: Scenario):
    """NoiseParams (Section 3.5.4) or None."""
    n = scenario.noise
    return None if n is None else n.params("scenario.noise")


def initial_state(scenario: Scenario, skid_height: float) -> np.ndarray:
    """[thesis order] x(0); z defaults to the skid height."""
    x0 = QuadrotorState(np.zeros(12))
    x0.z = skid_height
    check_names("scenario.initial_state", scenario.initial_state,
                STATE_NAMES)
    for name, value in scenario.initial_state.items():
        check_range(f"scenario.initial_state.{name}", value, -1e3, 1e3)
        setattr(x0, name, value)
    return x0[:]


def reference_values(scenario: Scenario) -> np.ndarray:
    """[rad, m] set-points per channel (phi, theta, psi, z, x, y)."""
    r = scenario.reference
    return np.array([math.radians(r.phi_deg), math.radians(r.theta_deg),
                     math.radians(r.psi_deg), r.z, r.x, r.y])


def figure_file(fig: FigureSpec) -> str:
    """File name stem of a figure: its ``file`` or fig<number>."""
    return fig.file or "fig" + fig.number.replace(".", "_")


def validate(scenario: Scenario) -> None:
    """Raises ValueError naming the first bad field. Touches no file."""
    s = scenario
    if not isinstance(s, Scenario):
        raise ValueError(f"expected a Scenario, got {type(s).__name__}")
    check_range("scenario.duration", s.duration, 0.0, 3600.0, lo_open=True)
    check_range("scenario.log_period", s.log_period, 1e-4, s.duration)
    check_int("scenario.seed", s.seed, 0, 2**31 - 1)
    sim = s.simulator
    check_choice("scenario.simulator.integration_scheme", sim.integration_scheme,
            ("runge_kutta2", "runge_kutta3", "runge_kutta5", "explicit_euler",
             "semi_explicit_euler", "implicit_euler", "radau1", "radau3",
             "bogacki_shampine3", "velocity_implicit_euler"))
    check_range("scenario.simulator.max_step_size", sim.max_step_size, 0.0,
           min(1.0, s.log_period) if not sim.use_error_control else 1.0,
           lo_open=True)
    check_range("scenario.simulator.accuracy", sim.accuracy, 0.0, 1.0,
           lo_open=True)
    cfg = plant_config(s)
    initial_state(s, cfg.quad.skid_height)
    # Controller.
    c = s.controller
    check_choice("scenario.controller.type", c.type, CONTROLLER_TYPES)
    check_range("scenario.controller.rate", c.rate, 0.0, 100000.0)
    if c.rate > 0 and 1.0 / c.rate < sim.max_step_size * 0.999 \
            and not sim.use_error_control:
        raise outside(
            "scenario.controller.rate", c.rate, 0.0,
            float(f"{1.0 / sim.max_step_size:g}"), unit="Hz",
            note=f"at most one update per fixed integration step "
            f"({sim.max_step_size} s)")
    if c.type != "adrc" and (c.landing_eso or c.landing_gains):
        raise ValueError(
            "scenario.controller.landing_eso / landing_gains apply to "
            f"type 'adrc' only (type is {c.type!r})")
    # References: Section 4.2.4 assumes |angle| <= 20 deg.
    r = s.reference
    for name in ("phi_deg", "theta_deg", "psi_deg"):
        check_range(f"scenario.reference.{name}", getattr(r, name), -20.0, 20.0)
    check_range("scenario.reference.z", r.z, 0.0, 100.0)
    for name in ("x", "y"):
        check_range(f"scenario.reference.{name}", getattr(r, name), -1e3, 1e3)
    if r.landing is not None:
        L = r.landing
        check_range("scenario.reference.landing.alpha", L.alpha, 0.0, 100.0,
               lo_open=True)
        check_range("scenario.reference.landing.beta", L.beta, 0.0, 100.0,
               lo_open=True)
        check_range("scenario.reference.landing.c", L.c, -100.0, 100.0)
        check_range("scenario.reference.landing.gamma", L.gamma, 0.0, 100.0,
               lo_open=True)
    # Disturbances: Plant B only.
    wind_params(s)
    noise_params(s)
    if s.wind is not None and s.plant.model != "B":
        raise ValueError("scenario.wind needs scenario.plant.model = 'B' "
                         "(Plant A has no wind input, Eq 4.1)")
    p = s.payload
    if p.drop_time is not None:
        check_range("scenario.payload.drop_time", p.drop_time, 0.0, s.duration)
        if s.plant.model != "B" or not s.plant.payload_attached:
            raise ValueError("scenario.payload.drop_time needs Plant B with "
                             "plant.payload_attached = true")
    if p.attach_time is not None:
        check_range("scenario.payload.attach_time", p.attach_time, 0.0,
               s.duration)
        if s.plant.model != "B" or s.plant.payload_attached:
            raise ValueError("scenario.payload.attach_time needs Plant B "
                             "with plant.payload_attached = false")
    if p.drop_time is not None and p.attach_time is not None:
        raise ValueError("scenario.payload: give drop_time or attach_time, "
                         "not both")
    check_range("scenario.payload.coupling_force", p.coupling_force, 0.0, 100.0)
    check_range("scenario.payload.coupling_duration", p.coupling_duration, 0.0,
           3600.0)
    if p.coupling_force > 0 and s.plant.model != "B":
        raise ValueError("scenario.payload.coupling_force needs Plant B "
                         "(the external_force input)")
    if s.arm is not None:
        check_range("scenario.arm.reference", s.arm.reference,
               cfg.arm.stroke_min, cfg.arm.stroke_max)
    for i, fig in enumerate(s.figures):
        check_choice(f"scenario.figures[{i}].kind", fig.kind, FIGURE_KINDS)
        if not fig.number:
            raise ValueError(f"scenario.figures[{i}].number is empty")
        if fig.kind in ("state", "velocity", "disturbance",
                        "estimation_error"):
            check_choice(f"scenario.figures[{i}].channel", fig.channel, CHANNELS)
        if fig.kind == "input":
            check_choice(f"scenario.figures[{i}].channel", fig.channel,
                    ("U1", "U2", "U3", "U4"))
        if fig.kind.startswith("arm_") and s.arm is None:
            raise ValueError(f"scenario.figures[{i}] (kind {fig.kind!r}) "
                             "needs scenario.arm")
    # Controller gains (Tables 6.2-6.5), by name.
    controller_gains(s)
    landing_gains(s)
    if s.arm is not None:
        arm_gains(s)


def controller_gains(scenario: Scenario):
    """BacksteppingGains (Table 6.2) or AdrcGains (Table 6.3), overridden
    by scenario.controller.gains."""
    c = scenario.controller
    cls = g.BacksteppingGains if c.type == "backstepping" else g.AdrcGains
    return _build("scenario.controller.gains", cls, c.gains)


def landing_gains(scenario: Scenario):
    """LandingAdrcGains (Table 6.4) in ADRC landing mode, else None."""
    c = scenario.controller
    if not c.landing_eso:
        return None
    return _build("scenario.controller.landing_gains", g.LandingAdrcGains,
                  c.landing_gains)


def arm_gains(scenario: Scenario):
    """ArmPdGains (Table 6.5), overridden by scenario.arm.gains."""
    return _build("scenario.arm.gains", g.ArmPdGains, scenario.arm.gains)


def _migrate(data, path: str):
    """Deprecated keys: ``random_seed`` is ``seed``."""
    return move_key(data, path, "random_seed", "seed")


def load_scenario(filename: str | pathlib.Path | None = None, *,
                  scenario_text: str | None = None,
                  defaults: Scenario | None = None) -> Scenario:
    """``defaults <- filename <- scenario_text``, strictly, then validated.

    Raises ValueError naming the field (unknown key, wrong type, value out
    of range) before anything is built or written.
    """
    scenario = load_typed(Scenario, filename=filename,
                          overrides=scenario_text, defaults=defaults,
                          migrate=_migrate)
    validate(scenario)
    return scenario
