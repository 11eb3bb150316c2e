"""The batched control blocks of the mission (issue 13) against their
single systems: BatchBacksteppingController against N
BacksteppingControllers, BatchAdrcController (with and without
``U_applied``) against N AdrcControllers, with the configuration the
product flies (the resolved short mission's controllers).

Each block and its N singles run alone in a Simulator with their inputs
fixed to per-tick values (different per sample and per tick; re-fixed
half a period before each tick), and are compared half a period after each
tick: outputs and discrete state per sample within TOL = 1e-12
(absolute, on numbers of order 1-100; the paths differ only in numpy's
array ufuncs against ``math`` and in the summation order of matrix
products, ~1e-16 relative).
"""


import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_quad.control import AdrcController, BacksteppingController
from drake_quad.control.batch_adrc import BatchAdrcController
from drake_quad.control.batch_backstepping import BatchBacksteppingController
from drake_quad.mission.resolve import resolve_mission
from drake_quad.mission.scenario import short_scenario

TOL = 1e-12
TICKS = 6


@pytest.fixture(scope="module")
def mission():
    return resolve_mission(short_scenario())


def _states(rng, n):
    """(N, 12) measured states about hover, one near the ground."""
    X = np.zeros((n, 12))
    X[:, [0, 2]] = rng.normal(0.0, 0.1, (n, 2))
    X[:, [1, 3, 5]] = rng.normal(0.0, 0.3, (n, 3))
    X[:, 4] = rng.normal(0.0, 0.2, n)
    X[:, 6] = rng.uniform(0.2, 5.0, n)
    X[0, 6] = 0.16                        # in ground effect
    X[:, [7, 9, 11]] = rng.normal(0.0, 0.5, (n, 3))
    X[:, [8, 10]] = rng.uniform(-3.0, 3.0, (n, 2))
    return X


def _references(rng, n):
    R = np.zeros((n, 18))
    R[:, [6, 9, 12, 15]] = rng.uniform(-1.0, 4.0, (n, 4))
    R[:, [7, 8, 10, 11, 13, 14, 16, 17]] = rng.normal(0.0, 0.3, (n, 8))
    return R


def _flat(per_sample):
    """(N, size) per-sample rows -> the component-major batch vector."""
    return np.asarray(per_sample, float).T.ravel()


def _run(system, ticks, period, setup=None):
    """Simulates ``system`` alone; ``ticks[k]`` (port name -> value) is
    fixed before tick k. Returns, per tick, the outputs and the discrete
    state half a period after it (and first right after Initialize)."""
    sim = Simulator(system)
    ctx = sim.get_mutable_context()

    def fix(values):
        for name, v in values.items():
            system.GetInputPort(name).FixValue(ctx, np.atleast_1d(v))

    def read():
        out = {system.get_output_port(i).get_name():
               system.get_output_port(i).Eval(ctx).copy()
               for i in range(system.num_output_ports())}
        return out, ctx.get_discrete_state(0).CopyToVector()

    fix(ticks[0])
    if setup is not None:
        setup(ctx)
    sim.Initialize()
    rows = [read()]
    for k, values in enumerate(ticks):
        fix(values)
        sim.AdvanceTo((k + 0.5) * period)
        rows.append(read())
    return rows


def _assert_batch_is_singles(batch_rows, single_rows, n, outputs):
    """Per tick and sample: the batch's outputs and discrete state (rows of
    the component-major layout) against the single system's."""
    for k, (b_out, b_x) in enumerate(batch_rows):
        Xb = b_x.reshape(-1, n)
        for j, rows in enumerate(single_rows):
            s_out, s_x = rows[k]
            assert Xb.shape[0] == s_x.size, (k, j)
            err = np.max(np.abs(Xb[:, j] - s_x))
            assert err <= TOL, f"discrete state, tick {k}, sample {j}: {err}"
            for name in outputs:
                got = b_out[name].reshape(-1, n)[:, j]
                err = np.max(np.abs(got - s_out[name]))
                assert err <= TOL, f"{name}, tick {k}, sample {j}: {err}"


@pytest.mark.parametrize("connected", [True, False],
                         ids=["wind_omega_payload", "state_reference_only"])
def test_batch_backstepping_is_the_sampled_controller_per_sample(
        mission, connected):
    """Four samples, the capsule on in two; at tick 3 sample 0 releases
    and sample 3 grasps (the per-sample m-bar switch); before the first tick
    and after Initialize both hold the hover thrust / the sampled inputs."""
    r, n = mission, 4
    ctrl = r.controllers
    kw = dict(plant_config=r.plant, gains=ctrl.flight, period=ctrl.period,
              payload_attached=r.deploy)
    rng = np.random.default_rng(2026)
    ticks = []
    for k in range(TICKS):
        t = {"state": _states(rng, n), "reference": _references(rng, n)}
        if connected:
            t["wind"] = rng.normal(0.0, 0.3, (n, 6))
            t["Omega_r"] = rng.normal(0.0, 30.0, (n, 1))
            t["payload_attached"] = np.array(
                [[1.0], [0.0], [1.0], [0.0]] if k < 3
                else [[0.0], [0.0], [1.0], [1.0]])
        ticks.append(t)
    batch = BatchBacksteppingController(n=n, **kw)
    singles = [BacksteppingController(**kw) for _ in range(n)]
    assert batch.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() \
        == singles[0].GetUniquePeriodicDiscreteUpdateAttribute().period_sec()
    b = _run(batch, [{p: _flat(v) for p, v in t.items()} for t in ticks],
             ctrl.period)
    s = [_run(sys, [{p: v[j] for p, v in t.items()} for t in ticks],
              ctrl.period) for j, sys in enumerate(singles)]
    _assert_batch_is_singles(b, s, n, ("U_command", "attitude_setpoint"))
    # Right after Initialize the initialisation event has sampled the
    # inputs (tick flag 1, compared with the singles' above).
    assert np.all(b[0][1].reshape(-1, n)[-1] == 1.0)
    # The payload flag changed the law (the comparison covered both models).
    if connected:
        assert len(batch._models) == 2
    # Before any event: the hover thrust of the construction-time model.
    hover = batch.GetOutputPort("U_command").Eval(
        batch.CreateDefaultContext()).reshape(4, n)
    one = singles[0].GetOutputPort("U_command").Eval(
        singles[0].CreateDefaultContext())
    assert np.array_equal(hover, np.repeat(one[:, None], n, axis=1))


def _adrc_systems(r, n):
    lc = r.controllers.landing
    kw = dict(plant_config=r.plant, gains=lc.gains,
              landing=r.controllers.landing_adrc,
              position_eso=lc.position_eso, altitude_imu=lc.altitude_imu,
              period=r.controllers.period)
    return BatchAdrcController(n=n, **kw), [AdrcController(**kw)
                                            for _ in range(n)]


@pytest.mark.parametrize("applied", [True, False],
                         ids=["U_applied", "own_command"])
def test_batch_adrc_is_the_landing_controller_per_sample(mission, applied):
    """Five samples with their own initial estimates (state and total
    disturbance), driven by the applied U (the mission) or their own
    command (the landing campaigns), with the mission's ESOs (position
    ESOs, IMU-aided altitude)."""
    r, n = mission, 5
    assert r.controllers.landing.altitude_imu is not None
    batch, singles = _adrc_systems(r, n)
    rng = np.random.default_rng(2027)
    x0 = _states(rng, n)
    d0 = np.column_stack([rng.normal(0.0, 0.5, (n, 3)),
                          -r.plant.quad.gravity + rng.normal(0.0, 0.5, n)])
    ticks = []
    for _ in range(TICKS):
        t = {"state": _states(rng, n), "reference": _references(rng, n),
             "acceleration": rng.normal(0.0, 1.0, (n, 3))}
        if applied:
            t["U_applied"] = np.column_stack([
                rng.uniform(14.0, 22.0, n), rng.normal(0.0, 0.2, (n, 3))])
        ticks.append(t)
    period = r.controllers.period
    b = _run(batch, [{p: _flat(v) for p, v in t.items()} for t in ticks],
             period, setup=lambda c: batch.SetInitialEstimate(c, x0, d0))
    s = [_run(sys, [{p: v[j] for p, v in t.items()} for t in ticks], period,
              setup=lambda c, sys=sys, j=j: sys.SetInitialEstimate(
                  c, x0[j], d0[j]))
         for j, sys in enumerate(singles)]
    _assert_batch_is_singles(b, s, n, ("U_command", "estimated_state"))
    # The lazy flag (the law of the sampled inputs) is the single's.
    flag = b[-1][1].reshape(-1, n)[-1]
    assert np.all(flag == (1.0 if applied else 0.0))


def test_batch_adrc_initial_estimates_need_one_row_per_sample(mission):
    batch, _ = _adrc_systems(mission, 3)
    ctx = batch.CreateDefaultContext()
    with pytest.raises(ValueError, match="states"):
        batch.SetInitialEstimate(ctx, np.zeros((2, 12)))
    with pytest.raises(ValueError, match="total_disturbances"):
        batch.SetInitialEstimate(ctx, np.zeros((3, 12)), np.zeros(4))


def test_batch_blocks_name_bad_sizes(mission):
    r = mission
    with pytest.raises(ValueError, match="period"):
        BatchBacksteppingController(
            n=2, plant_config=r.plant, gains=r.controllers.flight,
            period=None, payload_attached=True)
