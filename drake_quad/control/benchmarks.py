"""`drake-quad bench` rows of the control sub-package.

The 20 s Plant B + ADRC + wind + noise closed loop (Table 6.3 gains, the
altitude on the noise-modified ESO of Table 6.4, wind alpha = 0.1, beta =
0.25, n = 2 on every channel, sigma_z = 0.14 m sampled at 100 Hz, the
Section 6.2 reference: x = y = z = 5 m, angles 5 degrees, from hover at
5 m), in three configurations, each beside Drake's C++
``pydrake.examples.QuadrotorPlant`` + ``StabilizingLQRController`` run with
the *same* integrator settings in the same call:

- ``faithful``: Python plant + Python ADRC discrete at 1 kHz (the thesis
  law; the default of ``AdrcController``), fixed-step RK3 at 1 ms; and the
  same at the mission's control rate (100 Hz) with the mission campaigns'
  integrator (RK3, error control, steps <= 10 ms).
- ``thesis law, error-controlled``: Python plant + Python ADRC continuous
  (same law, state-dependent b0), RK3 or Bogacki-Shampine 3 with error
  control.
- ``linear ADRC, error-controlled``: Python plant + ``LinearAdrcController``
  (constant b0, all C++), RK3 or Bogacki-Shampine 3 with error control.
- both continuous controllers also on fixed-step RK3 at 10 ms, one step per
  noise sample (as accurate here as error control: tests/test_control_fast).

The C++ LQR loop is timed twice: bare (as Drake ships it) and with the same
SensorNoise (sigma_z = 0.14 m at 100 Hz) on its measurement, which gives it
the same event structure (a discontinuity every 10 ms) as our loop.

RTF = simulated time / CPU time of this process, best of ``repeats``
(process CPU time, not wall time, because the machine is usually shared;
on an idle machine the two agree since Drake runs this single-threaded).
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.symbolic import MakeVectorVariable
from pydrake.systems.analysis import (
    ApplySimulatorConfig, Simulator, SimulatorConfig)
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource, Multiplexer, SymbolicVectorSystem)

from drake_quad.control.adrc import AdrcController
from drake_quad.control.fast import FastAdrcController, LinearAdrcController
from drake_quad.control.gains import AdrcGains, LandingAdrcGains
from drake_quad.control.reference import REFERENCE_SIZE, make_reference
from drake_quad.plants import PlantConfig, hover_state
from drake_quad.plants.disturbances import (
    NoiseParams, SensorNoise, SinusoidalWind, WindParams)
from drake_quad.plants.quadrotor import QuadrotorPlant, quadrotor_dynamics

FIXED_RK3 = SimulatorConfig(integration_scheme="runge_kutta3",
                            max_step_size=0.001, use_error_control=False)
# Error control: accuracy 1e-3, steps at most one noise period (10 ms).
EC_RK3 = SimulatorConfig(integration_scheme="runge_kutta3",
                         max_step_size=0.01, accuracy=1e-3,
                         use_error_control=True)
# Fixed step equal to the noise period: one step per noise sample.
FIXED_RK3_10MS = SimulatorConfig(integration_scheme="runge_kutta3",
                                 max_step_size=0.01, use_error_control=False)
EC_BS3 = SimulatorConfig(integration_scheme="bogacki_shampine3",
                         max_step_size=0.01, accuracy=1e-3,
                         use_error_control=True)


def describe(config: SimulatorConfig) -> str:
    """The integrator settings in words (for the rows' notes)."""
    name = {"runge_kutta3": "RK3",
            "bogacki_shampine3": "Bogacki-Shampine 3"}.get(
        config.integration_scheme, config.integration_scheme)
    if not config.use_error_control:
        return f"fixed-step {name} at {config.max_step_size * 1e3:g} ms"
    return (f"{name}, error control, accuracy {config.accuracy:g}, "
            f"max step {config.max_step_size * 1e3:g} ms")


def _run(diagram, context, duration, config) -> dict:
    sim = Simulator(diagram, context)
    ApplySimulatorConfig(config, sim)
    sim.Initialize()
    c0, w0 = time.process_time(), time.perf_counter()
    sim.AdvanceTo(context.get_time() + duration)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    it = sim.get_integrator()
    return {"cpu": cpu, "wall": wall,
            "evals": it.get_num_derivative_evaluations(),
            "steps": it.get_num_steps_taken()}


def lqr_loop(*, noise: bool):
    """Drake's C++ quadrotor + LQR (hover at 1 m, from an offset), with or
    without SensorNoise (sigma_z = 0.14 m, 100 Hz) on its measurement."""
    from pydrake.examples import QuadrotorPlant, StabilizingLQRController
    b = DiagramBuilder()
    quad = b.AddSystem(QuadrotorPlant())
    lqr = b.AddSystem(StabilizingLQRController(quad, [0.0, 0.0, 1.0]))
    measured = quad.get_output_port(0)
    if noise:
        sn = b.AddSystem(SensorNoise(params=NoiseParams()))
        b.Connect(measured, sn.get_input_port())
        measured = sn.get_output_port()
    b.Connect(measured, lqr.get_input_port())
    b.Connect(lqr.get_output_port(), quad.get_input_port(0))
    d = b.Build()
    ctx = d.CreateDefaultContext()
    ctx.SetContinuousState(np.r_[0.5, -0.5, 1.5, np.zeros(9)])
    if noise:
        from pydrake.common import RandomGenerator
        d.SetRandomContext(ctx, RandomGenerator(1))
    return d, ctx


def adrc_loop(*, controller: str, period):
    """The benchmarked Plant B + ADRC + wind + noise loop."""
    d = MakeAdrcClosedLoop(plant_config=PlantConfig(model="B"),
                           plant="python", controller=controller,
                           landing=LandingAdrcGains(), period=period)
    ctx = d.CreateDefaultContext()
    set_closed_loop_state(d, ctx, hover_state(5.0), seed=1)
    return d, ctx


CONFIGURATIONS = (
    # (label, controller, period, integrator)
    ("faithful: Python ADRC discrete 1 kHz", "python", 0.001, FIXED_RK3),
    # The mission's control rate (100 Hz) with the mission campaigns'
    # integrator (drake_quad/scenarios/mc_mission_dryden_light_imu_aided.yaml: RK3, error control,
    # steps <= 10 ms).
    ("faithful: Python ADRC discrete 100 Hz (mission rate)", "python",
     0.01, EC_RK3),
    ("thesis law, Python ADRC continuous, RK3", "python", None, EC_RK3),
    ("thesis law, Python ADRC continuous, BS3", "python", None, EC_BS3),
    ("thesis law, Python ADRC continuous, RK3 10 ms", "python", None,
     FIXED_RK3_10MS),
    ("linear ADRC (C++), RK3", "linear", None, EC_RK3),
    ("linear ADRC (C++), BS3", "linear", None, EC_BS3),
    ("linear ADRC (C++), RK3 10 ms", "linear", None, FIXED_RK3_10MS),
)


def measure(duration: float, repeats: int = 1,
            configurations=CONFIGURATIONS) -> list[dict]:
    """Per configuration: best-of-``repeats`` runs of our loop and of both
    LQR loops, interleaved so each pair sees the same machine load."""
    out = []
    for label, controller, period, config in configurations:
        best = {}
        for _ in range(repeats):
            for key, make in (
                    ("ours", lambda: adrc_loop(controller=controller,
                                               period=period)),
                    ("lqr", lambda: lqr_loop(noise=False)),
                    ("lqr_noise", lambda: lqr_loop(noise=True))):
                r = _run(*make(), duration, config)
                if key not in best or r["cpu"] < best[key]["cpu"]:
                    best[key] = r
        out.append({"label": label, "integrator": describe(config),
                    "duration": duration, **best})
    return out


def bench_rows(quick: bool) -> list[dict]:
    T = 2.0 if quick else 20.0
    rows = []
    for m in measure(T, repeats=1 if quick else 2):
        ours, lqr, lqrn = m["ours"], m["lqr"], m["lqr_noise"]
        rtf = T / ours["cpu"]
        rtf_lqr, rtf_lqrn = T / lqr["cpu"], T / lqrn["cpu"]
        setting = (f"{T:g} s, {m['integrator']}; Plant B + ADRC (Table 6.3, "
                   "altitude ESO Eq 4.76/Table 6.4) + wind (0.1, 0.25, 2) + "
                   "noise (sigma_z 0.14 m, 100 Hz)")
        rows += [
            {"name": f"ADRC loop RTF [{m['label']}]", "value": rtf,
             "unit": "x real time (CPU)",
             # Target >= 60 at the mission's rate (gym-pybullet-drones'
             # PID loop runs 58.6x here).
             "target": ">= 60" if "mission rate" in m["label"] else ">= 100",
             "note": (f"{setting}; {ours['evals']} derivative evaluations, "
                      f"{ours['cpu'] / ours['evals'] * 1e6:.1f} us each; "
                      f"wall-clock RTF {T / ours['wall']:.3g}")},
            {"name": f"C++ QuadrotorPlant + LQR RTF [{m['integrator']}]",
             "value": rtf_lqr, "unit": "x real time (CPU)", "target": None,
             "note": (f"same run, same integrator; {lqr['evals']} "
                      "evaluations; with the same 100 Hz SensorNoise on its "
                      f"measurement: RTF {rtf_lqrn:.4g} ({lqrn['evals']} "
                      "evaluations)")},
            {"name": f"ADRC / C++ LQR RTF ratio [{m['label']}]",
             "value": rtf / rtf_lqr, "unit": "ratio", "target": ">= 0.35",
             "note": (f"vs the bare LQR loop; vs the LQR loop with the same "
                      f"noise: {rtf / rtf_lqrn:.3g}")},
        ]
    return rows


if __name__ == "__main__":
    import sys
    for row in bench_rows(quick="--quick" in sys.argv):
        print(f"{row['name']}: {row['value']:.4g} {row['unit']} "
              f"(target {row['target']}) -- {row['note']}")


# ------------------------------------------------ the benchmarked closed loop

class SymbolicQuadrotorPlant(Diagram):
    """Plant A or B (Eq 4.1/4.2) as a C++ SymbolicVectorSystem built from
    ``quadrotor_dynamics``.

    .. pydrake_system::

        name: SymbolicQuadrotorPlant
        input_ports:
        - U
        - wind (Plant B)
        output_ports:
        - state

    Same meaning as :class:`drake_quad.plants.QuadrotorPlant` with
    ``Omega_r`` computed from U (Eq 3.8), the payload fixed at
    ``config.payload_attached`` and no external force. ``wind`` must be
    connected (Plant B); use a zero source for no wind.
    """

    def __init__(self, *, config: PlantConfig | None = None):
        super().__init__()
        config = PlantConfig() if config is None else config
        self.config = config
        model_b = config.model == "B"
        n_u = 10 if model_b else 4
        x = MakeVectorVariable(12, "x")
        u = MakeVectorVariable(n_u, "u")
        kwargs = {}
        if model_b:
            kwargs = dict(wind=list(u[4:]),
                          payload=1.0 if config.payload_attached else 0.0)
        f = quadrotor_dynamics(
            list(x), list(u[:4]), config.parameter_vector().tolist(),
            model_b=model_b, ground_contact=config.ground_contact, **kwargs)
        b = DiagramBuilder()
        svs = b.AddNamedSystem("dynamics", SymbolicVectorSystem(
            state=x, input=u, dynamics=np.array(f), output=x))
        self.dynamics = svs
        if model_b:
            mux = b.AddNamedSystem("inputs", Multiplexer([4, 6]))
            b.Connect(mux.get_output_port(), svs.get_input_port())
            b.ExportInput(mux.get_input_port(0), "U")
            b.ExportInput(mux.get_input_port(1), "wind")
        else:
            b.ExportInput(svs.get_input_port(), "U")
        b.ExportOutput(svs.get_output_port(), "state")
        b.BuildInto(self)

    def SetState(self, root_context, state) -> None:
        """Sets the 12 plant states in the diagram's root context."""
        self.dynamics.GetMyMutableContextFromRoot(
            root_context).SetContinuousState(np.asarray(state, float))


def MakeAdrcClosedLoop(*, plant_config: PlantConfig | None = None,
                       gains: AdrcGains | None = None,
                       landing: LandingAdrcGains | None = None,
                       reference=None,
                       wind: WindParams | None = WindParams(),
                       noise: NoiseParams | None = NoiseParams(),
                       period: float | None = 0.001,
                       use_position_loop: bool = True,
                       fast: bool = True,
                       plant: str | None = None,
                       controller: str | None = None,
                       nominal_yaw: float | None = None) -> Diagram:
    """Plant + ADRC + wind + noise, named like the thesis's Fig 6.7x model.

    ``fast=True``: all C++ (:class:`SymbolicQuadrotorPlant`,
    :class:`FastAdrcController`); ``fast=False``: the Python
    ``QuadrotorPlant`` and ``AdrcController`` with the same wiring.
    ``plant`` ("python" or "symbolic") and ``controller`` ("python",
    "symbolic" or "linear") override ``fast`` per part. "linear" is
    :class:`LinearAdrcController` (continuous, ``period`` ignored) with
    ``nominal_yaw`` (default: the reference's yaw).
    ``reference``: a constant 18-vector (default Section 6.2: z = x = y =
    5 m, roll/pitch/yaw 5 degrees). ``wind``/``noise`` None: left out.
    Exported outputs: ``state``, ``measured_state``, ``U_command``,
    ``estimated_state``, ``total_disturbance``. Subsystems: ``plant``,
    ``adrc``, ``reference``, ``wind``, ``sensor_noise``.
    """
    plant_config = PlantConfig() if plant_config is None else plant_config
    if reference is None:
        d5 = np.radians(5.0)
        reference = make_reference(z=5.0, x=5.0, y=5.0, phi=d5, theta=d5,
                                   psi=d5)
    reference = np.asarray(reference, dtype=float)
    if reference.shape != (REFERENCE_SIZE,):
        raise ValueError(f"reference must have {REFERENCE_SIZE} entries, got "
                         f"shape {reference.shape}")
    plant_kind = plant or ("symbolic" if fast else "python")
    ctl_kind = controller or ("symbolic" if fast else "python")
    if plant_kind not in ("python", "symbolic"):
        raise ValueError(f"plant = {plant!r}; allowed: 'python', 'symbolic'")
    if ctl_kind not in ("python", "symbolic", "linear"):
        raise ValueError(f"controller = {controller!r}; allowed: 'python', "
                         "'symbolic', 'linear'")
    b = DiagramBuilder()
    if plant_kind == "symbolic":
        plant = b.AddNamedSystem("plant",
                                 SymbolicQuadrotorPlant(config=plant_config))
    else:
        plant = b.AddNamedSystem("plant", QuadrotorPlant(plant_config))
    if ctl_kind == "symbolic":
        ctl = b.AddNamedSystem("adrc", FastAdrcController(
            plant_config=plant_config, gains=gains, landing=landing,
            period=period, use_position_loop=use_position_loop))
    elif ctl_kind == "linear":
        yaw = float(reference[6]) if nominal_yaw is None else nominal_yaw
        ctl = b.AddNamedSystem("adrc", LinearAdrcController(
            plant_config=plant_config, gains=gains, landing=landing,
            use_position_loop=use_position_loop, nominal_yaw=yaw))
    else:
        ctl = b.AddNamedSystem("adrc", AdrcController(
            plant_config=plant_config, gains=gains, landing=landing,
            period=period, use_position_loop=use_position_loop))
    ref = b.AddNamedSystem("reference", ConstantVectorSource(reference))
    b.Connect(ref.get_output_port(), ctl.GetInputPort("reference"))
    b.Connect(ctl.GetOutputPort("U_command"), plant.GetInputPort("U"))
    if plant_config.model == "B":
        if wind is not None:
            w = b.AddNamedSystem("wind", SinusoidalWind(params=wind))
        else:
            w = b.AddNamedSystem("wind", ConstantVectorSource(np.zeros(6)))
        b.Connect(w.get_output_port(), plant.GetInputPort("wind"))
    if noise is not None:
        sn = b.AddNamedSystem("sensor_noise", SensorNoise(params=noise))
        b.Connect(plant.GetOutputPort("state"), sn.GetInputPort("state"))
        measured = sn.GetOutputPort("measured_state")
    else:
        measured = plant.GetOutputPort("state")
    b.Connect(measured, ctl.GetInputPort("state"))
    b.ExportOutput(plant.GetOutputPort("state"), "state")
    b.ExportOutput(measured, "measured_state")
    for name in ("U_command", "estimated_state", "total_disturbance"):
        b.ExportOutput(ctl.GetOutputPort(name), name)
    diagram = b.Build()
    diagram.set_name("adrc_closed_loop")
    return diagram


def set_closed_loop_state(diagram: Diagram, context, state,
                          seed: int | None = 0) -> None:
    """Seeds the noise, then puts the plant at ``state`` with the ESO
    estimating it (zero disturbance estimates), for either version.

    ``diagram``: a closed loop of :func:`MakeAdrcClosedLoop` (possibly
    inside a bigger diagram); ``context``: the *root* context.
    """
    from pydrake.common import RandomGenerator
    if seed is not None:
        diagram.SetRandomContext(
            diagram.GetMyMutableContextFromRoot(context),
            RandomGenerator(seed))
    plant = diagram.GetSubsystemByName("plant")
    ctl = diagram.GetSubsystemByName("adrc")
    state = np.asarray(state, dtype=float)
    if isinstance(plant, SymbolicQuadrotorPlant):
        plant.SetState(context, state)
    else:
        plant.GetMyMutableContextFromRoot(context).SetContinuousState(state)
    ctl.SetInitialEstimate(context, state)
