"""The mission's arm at width N against width 1: N = 3
samples with different parameters, and input sequences, the batch
block and N single blocks in ONE diagram (so one integrator takes the same
steps for both) driven by the same scripted inputs. (The plant at width N:
tests/test_plants_width.py; the capsules: tests/test_mission_capsules_width.py.)

- PrismaticArm (width N) vs PrismaticArm (width 1), each under its
  ArmPdController (width N, width 1), sampled (the mission's period) and continuous, one
  sample driven onto its end stop.

Tolerance: 1e-12 absolute on every output and state (the discrete states must
be equal). Measured on this machine: 0.0 everywhere (the batch runs the
same operation sequence on numpy float64 columns); the margin is for a
numpy whose sin/cos rounds differently from math's in the last ulp.
"""


import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from drake_quad.control.arm_pd import ArmPdController
from drake_quad.control.gains import ArmPdGains
from drake_quad.plants.arm import PrismaticArm
from drake_quad.plants.parameters import ArmParams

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
def test_batch_arm_matches_single(period):
    b = DiagramBuilder()
    script = b.AddSystem(_Script({"arm_reference": (2, _arm_reference)}))
    arm = b.AddNamedSystem("batch_arm", PrismaticArm(_ARMS, 9.81, n=N))
    ctrl = b.AddNamedSystem("batch_pd", ArmPdController(
        arm=_ARMS, gains=_GAINS, gravity=9.81,
        target=[a.stroke_min for a in _ARMS], period=period, n=N))
    b.Connect(script.GetOutputPort("arm_reference"),
              ctrl.GetInputPort("arm_reference"))
    b.Connect(arm.GetOutputPort("arm_state"), ctrl.GetInputPort("arm_state"))
    b.Connect(ctrl.GetOutputPort("U_tau"), arm.GetInputPort("U_tau"))
    arms = []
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
    diagram = b.Build()

    def check(ctx):
        return _compare(arm, arms, ctx, ["arm_state"])["arm_state"]

    q = np.array(_run(diagram, check, 3.0, 0.05))[:, :N]
    # Sample 1 rests on its end stop (0.12 m, a little overtravel).
    assert q[:, 1].max() == pytest.approx(0.12, abs=0.01)
    assert q[:, 2].max() > 0.09


def test_batch_arm_pd_bad_input():
    with pytest.raises(ValueError, match="target"):
        ArmPdController(arm=_ARMS, target=[0.05, 0.13, 0.1], n=N)
