"""The mission's batched bodies against their single systems: N = 3
samples with different parameters, layouts and input sequences, the batch
block and N single blocks in ONE diagram (so one integrator takes the same
steps for both) driven by the same scripted inputs. (The plant at width N:
tests/test_plants_width.py.)

- BatchSensorCapsules vs SensorCapsules: release -> fall -> ground impact
  (found per update tick and interpolated back to z = 0), a grasp with the
  arm extended -> COUPLED -> breakout -> IN_HAND, a grasp refused with the
  arm retracted, unload and reload edges at base;
- PrismaticArm (width N) vs PrismaticArm (width 1), each under its
  ArmPdController (width N, width 1), sampled (the mission's period) and continuous, one
  sample driven onto its end stop.

Tolerance: 1e-12 absolute on every output and state (the records must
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
from drake_quad.mission.batch_capsules import BatchSensorCapsules
from drake_quad.mission.capsule import (
    CapsuleStatus, CapsuleWorld, SensorCapsules, hand_position)
from drake_quad.mission.resolve import CapsuleLayout
from drake_quad.plants.arm import PrismaticArm
from drake_quad.plants.parameters import ArmParams, CapsuleParams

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


# ----------------------------------------------------------------- capsules
_PARAMS = [CapsuleParams(), CapsuleParams(mass=0.3, drag_coefficient=1.2),
           CapsuleParams(mass=0.15, attach_depth=0.3)]
_WORLDS = [CapsuleWorld(), CapsuleWorld(breakout_height=0.1),
           CapsuleWorld(breakout_height=0.2, coupling_force=1.5)]
# Sample 2 has capsule 1 on the ground from the start.
_GROUND_2 = (0.8, -0.5)
_LAYOUTS = [
    CapsuleLayout(n=3, initial_positions=None, in_hand=1, rack_xy=(-1, -1)),
    CapsuleLayout(n=3, initial_positions=None, in_hand=1, rack_xy=(2, 0.5)),
    CapsuleLayout(n=3, initial_positions=(None, _GROUND_2, None), in_hand=1,
                  rack_xy=(0, 3))]
_HOVER = [dict(z=2.0, x=0.5, y=0.2, phi=0.0, vx=0.0),
          dict(z=2.5, x=-1.0, y=1.0, phi=0.06, vx=0.0),
          dict(z=3.0, x=1.5, y=-0.5, phi=-0.03, vx=0.3)]
_SKID = 0.15


def _hover_state(j):
    h = _HOVER[j]
    x = np.zeros(12)
    x[0], x[6], x[8], x[10], x[9] = h["phi"], h["z"], h["x"], h["y"], h["vx"]
    return x


def _landing_xy(j):
    """Where sample j lands to grasp: 3 cm off the capsule it dropped
    (straight below the hand: zero horizontal velocity), or next to the
    capsule lying there from the start (sample 2)."""
    if j == 2:
        return _GROUND_2[0] + 0.05, _GROUND_2[1]
    hx, hy, _ = hand_position(_hover_state(j), _PARAMS[j].attach_depth)
    return hx + 0.03, hy - 0.02


def _vehicle(t, j):
    if t < 1.2:                       # hover, release at 0.2 s
        return _hover_state(j)
    x = np.zeros(12)
    if t < 2.0:                       # landed at the capsule
        x[6], (x[8], x[10]) = _SKID, _landing_xy(j)
    elif t < 3.0:                     # climb at 0.5 m/s
        x[6], (x[8], x[10]) = _SKID + 0.5 * (t - 2.0), _landing_xy(j)
        x[7] = 0.5
    else:                             # landed at the base
        x[6], x[8], x[10] = _SKID, 0.0, 0.0
    return x


def _gripper(t, j):
    # Closed, opened to land over the capsule, closed at 1.5 s; sample 2
    # (arm still retracted then) opens and closes again at 1.8 s.
    if j == 2:
        return [1.0 - _step(t, 1.3) + _step(t, 1.5) - _step(t, 1.7)
                + _step(t, 1.8)]
    return [1.0 - _step(t, 1.3) + _step(t, 1.5)]


def _arm(t, j):
    extend = 1.75 if j == 2 else 1.4
    return [0.1 * _step(t, extend), 0.0]


_CAPSULE_SIGNALS = {
    "state": (12, _vehicle),
    "release": (1, lambda t, j: [_step(t, 0.2 + 0.01 * j)]),
    "gripper_command": (1, _gripper),
    "arm_state": (2, _arm),
    "unload": (1, lambda t, j: [_step(t, 3.3 + 0.02 * j)]),
    "reload": (1, lambda t, j: [_step(t, 3.6)]),
}
_CAPSULE_OUTPUTS = ["payload_attached", "external_force", "holding",
                    "status"]


def _capsule_diagram():
    b = DiagramBuilder()
    script = b.AddSystem(_Script(_CAPSULE_SIGNALS))
    batch = b.AddNamedSystem("batch", BatchSensorCapsules(
        layouts=_LAYOUTS, params=_PARAMS, world=_WORLDS))
    singles = []
    for j, lay in enumerate(_LAYOUTS):
        singles.append(b.AddNamedSystem(f"capsules_{j}", SensorCapsules(
            n=lay.n, initial_positions=(None if lay.initial_positions is None
                                        else list(lay.initial_positions)),
            in_hand=lay.in_hand, rack_xy=lay.rack_xy, params=_PARAMS[j],
            world=_WORLDS[j])))
    for name in _CAPSULE_SIGNALS:
        b.Connect(script.GetOutputPort(name), batch.GetInputPort(name))
        for j, s in enumerate(singles):
            b.Connect(script.GetOutputPort(f"{name}_{j}"),
                      s.GetInputPort(name))
    return b.Build(), batch, singles


def _positions_of_singles(singles, ctx):
    """The singles' capsule_i_position ports in the batch's layout."""
    out = np.zeros((3 * 3, N))
    for j, s in enumerate(singles):
        sc = s.GetMyContextFromRoot(ctx)
        out[:, j] = np.concatenate([s.position_port(i).Eval(sc)
                                    for i in range(s.n)])
    return out.ravel()


def test_batch_capsules_match_single_through_a_whole_sortie():
    """Release -> fall -> impact, grasp (refused with the arm retracted
    for sample 2, then made) -> COUPLED -> breakout at each sample's
    height -> IN_HAND, unload and reload at base: every output, the
    capsule positions, the fall state and the records agree at every
    0.02 s; the final records are SensorCapsules.records'."""
    diagram, batch, singles = _capsule_diagram()

    def check(ctx):
        got = _compare(batch, singles, ctx, _CAPSULE_OUTPUTS)
        pos = batch.position_port().Eval(batch.GetMyContextFromRoot(ctx))
        np.testing.assert_allclose(pos, _positions_of_singles(singles, ctx),
                                   rtol=0, atol=TOL, err_msg="positions")
        for j, s in enumerate(singles):   # one sample's, for its camera
            sc = s.GetMyContextFromRoot(ctx)
            np.testing.assert_array_equal(
                batch.position_selection(j) @ pos,
                np.concatenate([s.position_port(i).Eval(sc)
                                for i in range(s.n)]))
        return got

    seen = _run(diagram, check, 4.0, 0.02)
    force = np.array([s["external_force"][2 * N:] for s in seen])  # (T, N)
    status = np.array([s["status"].reshape(3, N) for s in seen])  # (T,3,N)
    # Every sample was COUPLED (its own Eq 6.1 pull) and then broke out.
    for j in range(N):
        assert np.isclose(force[:, j].min(), -_WORLDS[j].coupling_force)
        assert force[-1, j] == 0.0
    # The capsule released fell (FALLING seen) and hit the ground.
    assert (status[:, 0, :] == CapsuleStatus.FALLING).any(axis=0).all()
    assert (status[:, 0, :] == CapsuleStatus.ON_GROUND).any(axis=0).all()


def _final_records():
    diagram, batch, singles = _capsule_diagram()
    sim = Simulator(diagram)
    sim.AdvanceTo(4.0)
    ctx = sim.get_context()
    return ([batch.records(batch.GetMyContextFromRoot(ctx), j)
             for j in range(N)],
            [s.records(s.GetMyContextFromRoot(ctx)) for s in singles])


def test_batch_capsules_records_per_sample():
    got, want = _final_records()
    assert got == want
    for j in range(2):   # dropped, grasped back, delivered; next loaded
        r = got[j]
        assert [c["status"] for c in r] == ["AT_BASE", "IN_HAND", "AT_BASE"]
        assert r[0]["impact_time"] is not None and 0.2 < r[0]["impact_time"]
        assert r[0]["grasp_time"] == pytest.approx(1.5, abs=0.006)
        assert r[0]["delivered_time"] is not None
    # Sample 2: the first closing (arm retracted) grasped nothing.
    assert got[2][1]["grasp_time"] == pytest.approx(1.8, abs=0.006)


def test_batch_capsules_bad_input():
    with pytest.raises(ValueError, match="layouts"):
        BatchSensorCapsules(layouts=[])
    with pytest.raises(ValueError, match=r"layouts\[1\].n"):
        BatchSensorCapsules(layouts=[_LAYOUTS[0], CapsuleLayout(
            n=2, initial_positions=None, in_hand=1, rack_xy=(0, 0))])
    with pytest.raises(ValueError, match="rate_hz"):
        BatchSensorCapsules(layouts=_LAYOUTS[:2], world=[
            CapsuleWorld(), CapsuleWorld(rate_hz=100.0)])
    with pytest.raises(ValueError, match="params"):
        BatchSensorCapsules(layouts=_LAYOUTS, params=_PARAMS[:2])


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
