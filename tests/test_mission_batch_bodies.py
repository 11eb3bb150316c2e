"""The mission's batched bodies against their single systems: N = 3
samples with different parameters and input sequences, the batch
block and N single blocks in ONE diagram (so one integrator takes the same
steps for both) driven by the same scripted inputs.

- BatchQuadrotorPlant (mission config, capsule attached) vs QuadrotorPlant:
  payload on / off / switched, an external force on and off, wind, one
  sample resting on its skids;
- BatchPrismaticArm + BatchArmPdController vs PrismaticArm +
  ArmPdController, sampled (the mission's period) and continuous, one
  sample driven onto its end stop.

Tolerance: 1e-12 absolute on every output and state (the discrete states must
be equal). Measured on this machine: 0.0 everywhere (the batch runs the
same operation sequence on numpy float64 columns); the margin is for a
numpy whose sin/cos rounds differently from math's in the last ulp.
"""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from drake_quad.control.arm_pd import ArmPdController
from drake_quad.control.batch_arm_pd import BatchArmPdController
from drake_quad.control.gains import ArmPdGains
from drake_quad.mission.resolve import resolve_mission
from drake_quad.plants.arm import PrismaticArm
from drake_quad.plants.batch import BatchPrismaticArm, BatchQuadrotorPlant
from drake_quad.plants.parameters import ArmParams
from drake_quad.plants.quadrotor import P, PlantConfig, QuadrotorPlant

N = 3
TOL = 1e-12


class _Script(LeafSystem):
    """Scripted inputs: for each name, ``fn(t, j)`` (a ``size`` vector) of
    sample j, on port ``<name>_<j>`` and stacked component-major on
    ``<name>`` (size N). The two carry the same floats."""

    def __init__(self, signals: dict):
        super().__init__()
        for name, (size, fn) in signals.items():
            self.DeclareVectorOutputPort(
                name, size * N,
                lambda c, o, fn=fn, size=size: o.SetFromVector(np.stack(
                    [np.asarray(fn(c.get_time(), j), float).reshape(size)
                     for j in range(N)], axis=1).ravel()),
                prerequisites_of_calc={self.time_ticket()})
            for j in range(N):
                self.DeclareVectorOutputPort(
                    f"{name}_{j}", size,
                    lambda c, o, fn=fn, j=j, size=size: o.SetFromVector(
                        np.asarray(fn(c.get_time(), j), float).reshape(size)),
                    prerequisites_of_calc={self.time_ticket()})


def _step(t, t0):
    return 1.0 if t >= t0 else 0.0


def _batch_of(vectors) -> np.ndarray:
    """N per-sample vectors -> the component-major batch vector."""
    return np.stack([np.asarray(v, float) for v in vectors], axis=1).ravel()


def _compare(batch, singles, ctx, names, record=None):
    """Every named output (and the continuous and discrete state) of the
    batch against the singles' stacked; returns the batch outputs."""
    got = {}
    for name in names:
        b = batch.GetOutputPort(name).Eval(batch.GetMyContextFromRoot(ctx))
        want = _batch_of([s.GetOutputPort(name).Eval(
            s.GetMyContextFromRoot(ctx)) for s in singles])
        np.testing.assert_allclose(b, want, rtol=0, atol=TOL, err_msg=name)
        got[name] = b
    bc = batch.GetMyContextFromRoot(ctx)
    sc = [s.GetMyContextFromRoot(ctx) for s in singles]
    np.testing.assert_allclose(
        bc.get_continuous_state_vector().CopyToVector(),
        _batch_of([c.get_continuous_state_vector().CopyToVector()
                   for c in sc]), rtol=0, atol=TOL, err_msg="xc")
    if bc.num_discrete_state_groups():
        np.testing.assert_array_equal(
            bc.get_discrete_state_vector().CopyToVector(),
            _batch_of([c.get_discrete_state_vector().CopyToVector()
                       for c in sc]), err_msg="records")
    return got


def _run(diagram, check, t_end, dt):
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    sim.Initialize()
    out = [check(ctx)]
    for t in np.arange(dt, t_end + 1e-9, dt):
        sim.AdvanceTo(float(t))
        out.append(check(ctx))
    return out


# ----------------------------------------------------------------- plant
def _plant_signals(cfg):
    m1 = cfg.parameter_vector()[P["m1"]]
    g = cfg.quad.gravity

    def U(t, j):
        return [m1 * g * (1.0 + 0.05 * j) + 0.3 * math.sin(3.0 * t + j),
                0.02 * math.sin(5.0 * t), -0.01 * j * math.cos(4.0 * t),
                0.005 * (j - 1)]

    def payload(t, j):
        # Always on, switched off at 0.3 s, always off.
        return [(1.0, 1.0 - _step(t, 0.3), 0.0)[j]]

    def force(t, j):
        on = _step(t, 0.2) - _step(t, 0.6)
        return [(0.4 * on, 0.0, 0.0), (0.0, -0.2, 0.1 * on),
                (0.0, 0.0, -0.98 * on)][j]

    return {"U": (4, U), "Omega_r": (1, lambda t, j: [20.0 * (j - 1)]),
            "wind": (6, lambda t, j: 0.1 * (j + 1) * np.array(
                [0.1, -0.1, 0.05, 0.2, math.sin(t), -0.3])),
            "payload_attached": (1, payload), "external_force": (3, force)}


def _plant_diagram(cfg, ports):
    b = DiagramBuilder()
    script = b.AddSystem(_Script(_plant_signals(cfg)))
    batch = b.AddNamedSystem("batch", BatchQuadrotorPlant(cfg, N))
    singles = [b.AddNamedSystem(f"plant_{j}", QuadrotorPlant(cfg))
               for j in range(N)]
    for name in ports:
        b.Connect(script.GetOutputPort(name), batch.GetInputPort(name))
        for j, s in enumerate(singles):
            b.Connect(script.GetOutputPort(f"{name}_{j}"),
                      s.GetInputPort(name))
    return b.Build(), batch, singles


def _set_plants(diagram, ctx, batch, singles):
    p0 = batch.config().parameter_vector()
    Ps, X0 = [], []
    for j, s in enumerate(singles):
        p = p0.copy()
        for name in ("m0", "m1", "Ixx0", "Ixx1"):
            p[P[name]] *= 1.0 + 0.1 * (j - 1)
        Ps.append(p)
        x = np.zeros(12)
        # On the skids; hovering at 1 m; at 0.5 m, tilted and moving.
        x[6] = (batch.config().quad.skid_height, 1.0, 0.5)[j]
        if j == 2:
            x[0], x[2], x[9], x[11] = 0.05, -0.03, 0.4, -0.2
        X0.append(x)
        sc = s.GetMyMutableContextFromRoot(ctx)
        sc.get_mutable_numeric_parameter(0).SetFromVector(p)
        sc.SetContinuousState(x)
    bc = batch.GetMyMutableContextFromRoot(ctx)
    batch.SetParameters(bc, np.stack(Ps, axis=1))
    bc.SetContinuousState(_batch_of(X0))


@pytest.mark.parametrize("ports", [
    ("U", "Omega_r", "wind", "payload_attached", "external_force"),
    ("U", "Omega_r")])
def test_batch_plant_with_payload_and_force_matches_single(ports):
    """The mission's plant config (capsule attached): payload and external
    force connected (switched during the run), or both disconnected (the
    config's payload, no force): batch == 3 QuadrotorPlants over 1 s."""
    cfg = resolve_mission().plant
    assert cfg.payload_attached and cfg.model == "B"
    diagram, batch, singles = _plant_diagram(cfg, ports)

    def check(ctx):
        return _compare(batch, singles, ctx, ["state"])["state"]

    sim = Simulator(diagram)
    _set_plants(diagram, sim.get_mutable_context(), batch, singles)
    ctx = sim.get_mutable_context()
    states = [check(ctx)]
    for t in np.arange(0.05, 1.0 + 1e-9, 0.05):
        sim.AdvanceTo(float(t))
        states.append(check(ctx))
    # The samples really differ (the payload switch and force act).
    z = np.array(states)[:, 6 * N:7 * N]
    assert np.ptp(z[-1]) > 0.1


def test_batch_plant_rejects_plant_a():
    with pytest.raises(ValueError, match="model='B'"):
        BatchQuadrotorPlant(PlantConfig(model="A"), 2)
    with pytest.raises(ValueError, match="n = 0"):
        BatchQuadrotorPlant(PlantConfig(model="B"), 0)


# ----------------------------------------------------------------- arm
_ARMS = [ArmParams(), ArmParams(mass=0.3, stroke_max=0.12),
         ArmParams(mass=0.15, stroke_min=0.01, stroke_max=0.2)]
_GAINS = [ArmPdGains(), ArmPdGains(kp=2.0, kd=1.5),
          ArmPdGains(kp=0.9, kd=0.7)]


def _arm_reference(t, j):
    # Out to 0.10 m; sample 1 is then commanded past its 0.12 m stop;
    # back in at 2 s (sample 2 below its 0.01 m stop).
    q = 0.1 * _step(t, 0.1 * j)
    if j == 1:
        q += 0.1 * _step(t, 0.8)
    return [q - q * _step(t, 2.0), 0.0]


@pytest.mark.parametrize("period", [0.01, None])
def test_batch_arm_and_pd_match_single(period):
    b = DiagramBuilder()
    script = b.AddSystem(_Script({"arm_reference": (2, _arm_reference)}))
    arm = b.AddNamedSystem("batch_arm", BatchPrismaticArm(_ARMS, 9.81))
    ctrl = b.AddNamedSystem("batch_pd", BatchArmPdController(
        arms=_ARMS, gains=_GAINS, gravity=9.81,
        target=[a.stroke_min for a in _ARMS], period=period))
    b.Connect(script.GetOutputPort("arm_reference"),
              ctrl.GetInputPort("arm_reference"))
    b.Connect(arm.GetOutputPort("arm_state"), ctrl.GetInputPort("arm_state"))
    b.Connect(ctrl.GetOutputPort("U_tau"), arm.GetInputPort("U_tau"))
    arms, ctrls = [], []
    for j in range(N):
        a = b.AddNamedSystem(f"arm_{j}", PrismaticArm(_ARMS[j], 9.81))
        c = b.AddNamedSystem(f"pd_{j}", ArmPdController(
            arm=_ARMS[j], gains=_GAINS[j], gravity=9.81,
            target=_ARMS[j].stroke_min, period=period))
        b.Connect(script.GetOutputPort(f"arm_reference_{j}"),
                  c.GetInputPort("arm_reference"))
        b.Connect(a.GetOutputPort("arm_state"), c.GetInputPort("arm_state"))
        b.Connect(c.GetOutputPort("U_tau"), a.GetInputPort("U_tau"))
        arms.append(a)
        ctrls.append(c)
    diagram = b.Build()

    def check(ctx):
        _compare(ctrl, ctrls, ctx, ["U_tau"])
        return _compare(arm, arms, ctx, ["arm_state"])["arm_state"]

    q = np.array(_run(diagram, check, 3.0, 0.05))[:, :N]
    # Sample 1 rests on its end stop (0.12 m, a little overtravel).
    assert q[:, 1].max() == pytest.approx(0.12, abs=0.01)
    assert q[:, 2].max() > 0.09


def test_batch_arm_pd_disconnected_reference_and_bad_input():
    """Disconnected reference: each sample's own target."""
    ctrl = BatchArmPdController(arms=_ARMS, gains=ArmPdGains(),
                                target=[0.05, 0.1, 0.15])
    ctx = ctrl.CreateDefaultContext()
    ctrl.GetInputPort("arm_state").FixValue(ctx, np.zeros(2 * N))
    got = ctrl.GetOutputPort("U_tau").Eval(ctx)
    for j in range(N):
        s = ArmPdController(arm=_ARMS[j], target=[0.05, 0.1, 0.15][j])
        sc = s.CreateDefaultContext()
        s.GetInputPort("arm_state").FixValue(sc, np.zeros(2))
        assert got[j] == s.GetOutputPort("U_tau").Eval(sc)[0]
    with pytest.raises(ValueError, match="target"):
        BatchArmPdController(arms=_ARMS, target=0.13)   # past arm 1's stop
    with pytest.raises(ValueError, match="gains"):
        BatchArmPdController(arms=_ARMS, gains=_GAINS[:2])
    with pytest.raises(ValueError, match="arms"):
        BatchPrismaticArm([])
