"""The batched mission path (mission.fly: MakeMissionDiagram of n missions
at width n) against the single loop (simulate_mission), on the campaign's own configuration
(mc_mission_dryden_light_imu_aided.yaml: short missions, Dryden, sensor and IMU
noise, mass/inertia and rotor-limit draws), flat field.

Tolerance of batch == single:
- fixed step (the mission scenario's RK2, 10 ms): every sample takes the
  steps it takes alone, so outcome, failure reason, final mode, transitions,
  simulated time, frames and retries are identical, and the states agree
  within 1e-9 (numpy's summation order against the scalar path's, ~1e-16
  relative per step) until the camera's first fix. From then on the fix is
  a function of the pixel image and the vehicle's pose at the frame: a pose
  difference far below a pixel leaves the image as it was and moves the
  attitude-compensated fix by the depth times the tilt difference (5 m per
  rad), while the position loop (5 rad/s) answers a set-point change with a
  tilt of k1/g = 2.5 rad per metre. Below a pixel that loop gains more than
  1 per frame, so rounding differences grow to the centroid's resolution
  (measured: 1e-14 m at the first fix, 7 mm at most mid-descent), and the
  errors and speeds agree within 1 mm;
- error control (RK3, accuracy 1e-3, what the campaign flies): the batch's
  steps are set by its worst sample, so each sample is integrated at least
  as finely as alone but not on the same steps. Outcomes, frames within 5 %,
  and the errors within 5 mm agree (measured on the CLI test's seeds: frames
  equal, landing errors within 2.4e-7 m; the same sample in batches of 16
  and of 48 within 7e-7 m).

The faults kind (mc_mission_faults.yaml, fixed step) flies its faults in
as few diagrams as they share: each fault's row equals its single row to
1e-9.
"""

import csv
import dataclasses
import json
import math

import numpy as np
import pytest
import yaml

from drake_quad.campaigns import montecarlo as mc
from drake_quad.campaigns.fault_catalog import FAULTS
from drake_quad.campaigns.kinds import mission_row, run_fault, run_fault_batch
from drake_quad.campaigns.mc_schema import batch_size, with_scenario
from drake_quad.campaigns.sampling import fault_scenario, mission_scenario_for
from drake_quad.mission.diagram import check_shared, shared_groups
from drake_quad.mission.fly import fly_missions
from drake_quad.mission.resolve import resolve_mission
from drake_quad.mission.run import mission_report, simulate_mission
from drake_quad.mission.scenario import (
    CameraBlackoutSection, GustSection, MissionScenario, load_mission)
from drake_quad.scenario.catalog import scenario_file
from drake_quad.scenario.deprecated import DeprecatedKeyWarning
from drake_quad.vision.field import FieldConfig

YAML = scenario_file("mc_mission_dryden_light_imu_aided")
TOL = 1e-9
# [m, m/s] batch against single once camera fixes steer (module doc).
CAMERA_TOL = 1e-3
NUMBERS = ("landing_error", "landing_dx", "landing_dy", "release_error",
           "touchdown_speed", "touchdown_time")


def _config(**kw):
    return with_scenario(mc.load_montecarlo(YAML),
                         field=FieldConfig(realistic=False), **kw)


def _scenarios(config, n, base_seed=4242):
    samples = [mc.draw_sample(config, mc.sample_seed(base_seed, i))
               for i in range(n)]
    return samples, [mission_scenario_for(config, s) for s in samples]


def _same(a, b, tol):
    a, b = float(a), float(b)
    return (math.isnan(a) and math.isnan(b)) or abs(a - b) <= tol


def test_the_batch_refuses_what_it_does_not_fly_before_building():
    config = _config()
    _, (s0, s1) = _scenarios(config, 2)
    cases = [
        (dataclasses.replace(s1, transit=dataclasses.replace(
            s1.transit, enabled=True)),
         r"missions\[1\]\.transit\.enabled differs"),
        (dataclasses.replace(s1, controller_rate=50.0),
         r"missions\[1\]\.controllers differs"),
        (dataclasses.replace(s1, duration=120.0),
         r"missions\[1\]\.run\.duration differs"),
        (dataclasses.replace(s1, landing_beta=s1.landing_beta + 0.5),
         r"missions\[1\]\.supervisor \(but descent_offset\) differs"),
    ]
    for bad, match in cases:
        with pytest.raises(ValueError, match=match):
            check_shared([resolve_mission(s0), resolve_mission(bad)])
        with pytest.raises(ValueError, match=match):
            fly_missions([s0, bad])   # refused before any build
    # The deprecated noise_streams key (every noise source draws the seeded
    # streams, so the batch flies any mission's noise): read for one
    # release with a warning naming mission.seed, its old values only, in a
    # mission file and in a campaign's base scenario.
    with pytest.warns(DeprecatedKeyWarning, match=r"mission\.noise_streams "
                      r"is deprecated; use mission\.seed"):
        assert load_mission(overrides="{noise_streams: random_source}").seed \
            == 0
    with pytest.raises(ValueError, match=r"mission\.noise_streams = 'numpy'"
                       r".*'random_source', 'seeded'"):
        load_mission(overrides="{noise_streams: numpy}")
    old = yaml.safe_load(open(YAML))
    old["scenario"]["noise_streams"] = "seeded"
    with pytest.warns(DeprecatedKeyWarning,
                      match=r"montecarlo\.scenario\.noise_streams"):
        mc.montecarlo_from_dict(old)
    for bad in (0, 257, 2.5):
        with pytest.raises(ValueError, match=r"montecarlo\.batch_size"):
            mc.montecarlo_from_dict(dict(yaml.safe_load(open(YAML)),
                                         batch_size=bad))


@pytest.mark.slow
def test_fixed_step_batch_gives_each_mission_its_single_run():
    # The mission's own fixed-step RK2 at 10 ms.
    config = _config(simulator=MissionScenario().simulator)
    samples, scenarios = _scenarios(config, 2)
    # Sample 1 starts 60 m out, beyond the guard's 50 m envelope: it stops
    # at once with its own cause and must not disturb sample 0. (Two full
    # missions in one batch: the CLI test below; every block against N
    # single systems: the batch block tests.)
    far = dataclasses.replace(scenarios[1], base=[60.0, 0.0])
    # Sample 0 flies a gust during its descent and a camera blackout over
    # the stored point, keyed to its own supervisor mode (sample 1 has
    # neither).
    faulty = dataclasses.replace(scenarios[0], faults=dataclasses.replace(
        scenarios[0].faults,
        gust=GustSection(start_mode="DESCEND", delay=0.5, length=1.5,
                         peak_speed=2.0, direction=[0.0, 1.0, 0.0]),
        camera_blackout=CameraBlackoutSection(start_mode="HOVER_CAMERA",
                                              delay=0.0, length=1.0)))
    runs = fly_missions([faulty, far])
    alone = simulate_mission(far)
    assert runs[1].fault == alone.fault == "diverged_position"
    assert runs[1].fault_time == alone.fault_time
    single = simulate_mission(faulty)
    b, s = mission_row(config, runs[0], samples[0]), mission_row(
        config, single, samples[0])
    for k in ("outcome", "failure_reason", "final_mode", "sim_time",
              "camera_frames", "retries"):
        assert b[k] == s[k], (k, b[k], s[k])
    # The deployment, flown before any fix: to 1e-9.
    assert _same(b["release_error"], s["release_error"], TOL)
    tb, xb = runs[0].logs["logger_state"]
    ts, xs = single.logs["logger_state"]
    tv, vision = single.logs["logger_vision"]
    first_fix = tv[np.argmax(vision[:, 3] > 0.5)]
    before = ts < first_fix
    assert before.sum() > 1000 and np.array_equal(tb[before], ts[before])
    assert np.abs(xb[before] - xs[before]).max() < TOL
    assert b["touchdown_time"] == s["touchdown_time"]
    for k in NUMBERS:
        assert _same(b[k], s[k], CAMERA_TOL), (k, b[k], s[k])
    rb, rs = mission_report(runs[0]), mission_report(single)
    assert rb["transitions"] == rs["transitions"]
    assert rb["success"] and rb["final_mode"] == "DONE"
    assert _same(rb["thrust_integral"], rs["thrust_integral"],
                 1e-6 * rs["thrust_integral"])
    # The logs stop where the sample stopped.
    for name, (t, _) in runs[0].logs.items():
        assert t[-1] <= runs[0].final_time + 1e-9, name


@pytest.mark.slow
def test_the_cli_flies_mission_batches_by_default_and_single_on_request(
        tmp_path):
    from drake_quad.cli import main
    data = yaml.safe_load(open(YAML))
    data.update(n=2, seed=4243, workers=1)
    data["scenario"]["field"] = {"realistic": False}
    scenario = tmp_path / "mc_mission_batch.yaml"
    scenario.write_text(yaml.safe_dump(data))
    rows = {}
    # Both samples in one batch; the first one alone on request.
    for flag in ([], ["--single", "--n", "1"]):
        out = tmp_path / ("single" if flag else "batch")
        assert main(["montecarlo", str(scenario), "--out", str(out),
                     "--no-progress", *flag]) == 0
        summary = json.loads((out / "summary.json").read_text())
        assert summary["backend"]["batch_size"] == (1 if flag else 16)
        with open(out / "samples.csv") as f:
            rows[bool(flag)] = list(csv.DictReader(f))
    assert len(rows[False]) == 2 and len(rows[True]) == 1
    assert rows[False][0]["outcome"] == rows[False][1]["outcome"] == "success"
    for b, s in zip(rows[False], rows[True]):
        assert b["seed"] == s["seed"] and b["outcome"] == s["outcome"]
        assert b["batch_size"] == "2"
        assert abs(int(b["camera_frames"]) - int(s["camera_frames"])) <= \
            0.05 * int(s["camera_frames"])
        for k in ("landing_error", "release_error"):
            assert _same(b[k], s[k], 5e-3), (k, b[k], s[k])


def _faults_config(names):
    config = mc.load_montecarlo(scenario_file("mc_mission_faults"))
    return dataclasses.replace(with_scenario(
        config, field=FieldConfig(realistic=False)), faults=list(names))


def test_faults_share_a_diagram_unless_they_change_what_a_batch_shares():
    # No deployment (capsule_absent: the plant's payload, the plan, the
    # capsules) changes what a batch shares; the other faults are the
    # samples' own (descent offset, rotor limits, the true capsule mass,
    # gust, camera blackouts).
    names = sorted(FAULTS)
    config = _faults_config(names)
    groups = shared_groups([resolve_mission(fault_scenario(config, f))
                            for f in names])
    named = sorted(sorted(names[k] for k in g) for g in groups)
    assert named == sorted([["capsule_absent"],
                            sorted(set(names) - {"capsule_absent"})])
    assert batch_size(config) == 16


@pytest.mark.slow
def test_fault_batches_give_each_fault_its_single_row():
    names = ["landed_beside_capsule", "capsule_absent", "one_rotor_limited"]
    config = _faults_config(names)
    rows = run_fault_batch(config, names)
    assert [r["batch_size"] for r in rows] == [2, 1, 2]
    for name, b in zip(names, rows):
        s = run_fault(config, name)
        for k in ("fault", "outcome", "failure_reason", "final_mode",
                  "sim_time", "camera_frames", "retries", "fault_ok"):
            assert b[k] == s[k], (name, k, b[k], s[k])
        for k in NUMBERS:
            assert _same(b[k], s[k], TOL), (name, k, b[k], s[k])
        assert b["fault_ok"], name
