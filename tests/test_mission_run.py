"""Shortened full missions through the real diagram (plant B, controllers,
camera rendering, OpenCV detection): success, the failure paths ending in the
specified safe mode, determinism, strict input, and the CLI outputs."""

import dataclasses as dc
import json

import numpy as np
import pytest

from drake_quad.mission.supervisor.modes import Mode
from drake_quad.mission.run import (
    mission_report, simulate_mission, write_mission_outputs)
from drake_quad.mission.scenario import (
    FaultSection, MissionScenario, WindSection, load_mission, short_scenario)


def _modes(report):
    return [e["to"] for e in report["transitions"]]


@pytest.fixture(scope="module")
def full_run():
    return simulate_mission(short_scenario(save_frames=True))


@pytest.mark.slow
def test_shortened_full_mission_succeeds(full_run, tmp_path):
    rep = mission_report(full_run)
    assert rep["success"], rep["reason"]
    assert rep["final_mode"] == "DONE"
    modes = _modes(rep)
    for m in ("ALTITUDE_ADJUST", "RELEASE", "LAND", "ON_GROUND",
              "HOVER_CAMERA", "ALIGN", "ATTITUDE_LOCK", "DESCEND",
              "TOUCHDOWN", "EXTEND_ARM", "GRASP", "LIFT_OFF", "DONE"):
        assert m in modes, m
    c = rep["capsules"][0]
    # Released at h = 2 m: impact energy close to m g h (drag is small).
    assert c["impact_energy"] == pytest.approx(0.2 * 9.81 * 2.0, rel=0.05)
    assert c["impact_error"] < 0.15
    assert c["landing_error"] < 0.12          # inside the zone of reach
    phases = c["landing_error_by_phase"]
    assert phases["touchdown"] == c["landing_error"]
    assert 0.0 <= phases["align_end"] < 0.12 and 0.0 <= phases["at_1m"] < 0.12
    assert c["retrieved"] and c["grasp_in_zone_true"]
    assert rep["camera_frames_rendered"] > 0
    assert rep["thrust_integral"] > 0
    paths = write_mission_outputs(full_run, tmp_path)
    for name in ("mission.json", "path_3d.png", "altitude_modes.png",
                 "xy_track.png", "inputs.png", "diagram.svg", "frames.png"):
        assert paths[name].stat().st_size > 0, name
    labels = {k.split("_t")[0][len("frames/") + 3:] for k in paths
              if k.startswith("frames/")}
    assert {"falling_capsule", "hover_camera", "align",
            "descent_1m"} <= labels, labels
    # A second write into the same directory leaves no stale frames.
    n_frames = len(list((tmp_path / "frames").glob("*.png")))
    write_mission_outputs(full_run, tmp_path)
    assert len(list((tmp_path / "frames").glob("*.png"))) == n_frames
    assert rep["summary"]["retrieved"] == 1 and rep["summary"]["sorties"] == 2
    written = json.loads((tmp_path / "mission.json").read_text())
    # Every parameter that flew: the supervisor the diagram holds.
    sup = full_run.diagram.GetSubsystemByName("supervisor").params
    assert written["resolved"]["supervisor"]["touchdown_thrust"] == \
        sup.touchdown_thrust == pytest.approx(0.7 * 1.8 * 9.81 / 2.0)
    assert written["resolved"]["supervisor"]["arrive_dwell"] == 0.5
    svg = (tmp_path / "diagram.svg").read_text()
    for name in ("supervisor", "capsules", "controller_selector",
                 "landing_controller", "flight_controller", "capsule_vision"):
        assert name in svg


@pytest.mark.slow
def test_controller_told_of_the_mass_change_no_offset_after_release(
        full_run):
    # The capsules' payload signal feeds the plant and the backstepping
    # model alike, so the 0.2 kg drop at release (and the pick-up) leaves no
    # steady altitude offset. Told nothing (the thesis's fixed model, 6.3.3)
    # the same run held z about 0.07 m above the reference after release.
    cm = full_run.diagram.connection_map()
    wired = {(a.get_name(), a.get_input_port(i).get_name()):
             (b.get_name(), b.get_output_port(o).get_name())
             for (a, i), (b, o) in cm.items()}
    assert wired[("flight_controller", "payload_attached")] == \
        ("capsules", "payload_attached")
    assert wired[("plant", "payload_attached")] == \
        ("capsules", "payload_attached")
    rep = mission_report(full_run)
    ts, X = full_run.logs["logger_state"]
    tr, R = full_run.logs["logger_reference"]
    tp, P = full_run.logs["logger_payload"]
    checked = set()
    for seg in rep["timeline"]:
        # (HOVER_RELEASE is held by the landing ADRC, which is told
        # nothing and estimates the mass change instead.)
        if seg["mode"] not in ("CLIMB", "RETURN_TO_BASE", "FLY_TO_STORED"):
            continue
        # The second half of the segment (the transfer's transient over).
        a, b = seg["start"], seg["end"]
        sel = (ts >= 0.5 * (a + b)) & (ts <= b)
        ez = X[sel, 6] - np.interp(ts[sel], tr, R[:, 9])
        payload = round(float(np.interp(b, tp, P[:, 0])))
        assert abs(ez.mean()) < 0.03, (seg, payload, ez.mean())
        checked.add(payload)
    assert checked == {0, 1}   # flown with and without the capsule


@pytest.mark.slow
def test_descents_settle_without_bouncing(full_run):
    # With sigma_z = 0.14 m, b0 = G(z measured) made the vehicle bounce
    # between the skid height and ~0.3 m for 5-7 s before touchdown was
    # declared; a flare (thrust ceiling below 0.25 m) let it settle. The
    # default imu_aided landing ADRC needs none: its ceiling only spools the
    # rotors down once the skids are (about) on the ground. Every descent: first
    # skid contact -> touchdown < 2.5 s, no bounce back above 0.25 m in
    # between, and the skids touch slower than 0.3 m/s.
    rep = mission_report(full_run)
    ts, X = full_run.logs["logger_state"]
    skid = 0.15
    descents = [e for e in rep["timeline"] if e["mode"] in ("LAND",
                                                           "DESCEND")]
    assert len(descents) == 3
    for d in descents:
        sel = (ts >= d["start"]) & (ts <= d["end"])
        contact = ts[sel & (X[:, 6] <= skid + 0.005)]
        assert contact.size, d
        after = sel & (ts >= contact[0])
        assert d["end"] - contact[0] < 2.5, d
        assert X[after, 6].max() < 0.25, (d, X[after, 6].max())
        first = np.flatnonzero(sel & (X[:, 6] <= skid + 0.005))[0]
        assert abs(X[first, 7]) < 0.3, (d, X[first, 7])
    assert full_run.scenario.landing_controller == "imu_aided"
    flares = [e for e in rep["events"] if e["kind"] == "flare"]
    assert len(flares) == 3
    for e in flares:
        # Spool-down at 0.18 m of the IMU-aided estimate (3 cm above the
        # skids), a few centimetres off: within 3 std of the estimate's
        # error (z^ error std about 2.5 cm).
        assert np.interp(e["t"], ts, X[:, 6]) < skid + 0.03 + 3 * 0.025, e


@pytest.mark.slow
def test_landed_vehicle_rests_motors_off_and_stays_put(full_run):
    # Settled, arm out, grasp: motors off (mission.supervisor.modes), the full weight
    # on the skids, so the Coulomb friction holds the vehicle against the
    # thesis wind (0.1 + 0.25 sin 2t m/s^2 per axis, well below mu g).
    rep = mission_report(full_run)
    ts, X = full_run.logs["logger_state"]
    tu, U = full_run.logs["logger_U"]
    ground = [e for e in rep["timeline"]
              if e["mode"] in ("TOUCHDOWN", "EXTEND_ARM", "GRASP")]
    assert {e["mode"] for e in ground} == {"TOUCHDOWN", "EXTEND_ARM",
                                           "GRASP"}
    for e in ground:
        # The mixer's U a tick after entering the mode, to the mode's end.
        sel = (tu > e["start"] + 0.02) & (tu < e["end"])
        assert np.abs(U[sel]).max() < 1e-9, e
    t0 = min(e["start"] for e in ground) + 0.3
    t1 = max(e["end"] for e in ground)
    sel = (ts >= t0) & (ts <= t1)
    moved = np.hypot(X[sel, 8] - X[sel, 8][0], X[sel, 10] - X[sel, 10][0])
    assert moved.max() < 0.01


@pytest.mark.slow
def test_supervisor_reads_the_imu_aided_altitude(full_run):
    # The supervisor's state input carries the landing ADRC's z^, z^'
    # (error std about 2.5 cm) instead of the 0.14 m-noise measurement.
    d, root = full_run.diagram, full_run.context

    def out(name, port):
        sys = d.GetSubsystemByName(name)
        return sys.GetOutputPort(port).Eval(sys.GetMyContextFromRoot(root))
    y = out("navigation_state", "y")
    est = out("landing_controller", "estimated_state")
    measured = out("sensor_noise", "measured_state")
    assert y[6] == est[6] and y[7] == est[7]
    assert np.array_equal(np.delete(y, [6, 7]), np.delete(measured, [6, 7]))


@pytest.mark.slow
def test_shortened_two_point_spread_deploys_and_retrieves_both():
    # Two survey points on either side of the base: four sorties (load,
    # deploy, return; fly out, grasp, return, unload), exact mass each way.
    sc = short_scenario(survey_points=[[2.0, 1.5], [-1.5, 2.0]],
                        duration=300.0)
    run = simulate_mission(sc)
    rep = mission_report(run)
    assert rep["success"], rep["reason"]
    sm = rep["summary"]
    assert sm["points"] == 2 and sm["sorties"] == 4
    assert sm["deployed"] == 2 and sm["retrieved"] == 2
    assert sm["all_grasps_in_zone_of_reach"]
    assert sm["landing_error"]["max"] < 0.12
    reasons = [e["reason"] for e in rep["transitions"]]
    assert any("loading capsule 1" in r for r in reasons)
    assert any("unloading capsule 0" in r for r in reasons)
    # The planned order: the sortie distance is base -> point -> base for
    # every deployment and retrieval.
    import math
    assert rep["plan"]["sortie_distance"] == pytest.approx(sum(
        2 * math.dist((0, 0), c[k]) for c in
        ([c["survey_point"] for c in rep["capsules"]],
         [c["stored_point"] for c in rep["capsules"]]) for k in range(2)))
    for k, c in enumerate(rep["capsules"]):
        assert c["index"] == k and c["grasp"] == "success"
        assert c["impact_error"] < 0.15 and c["in_zone_of_reach"]
        assert c["grasp_in_zone_true"]
    # The first retrieved capsule went to the rack; the last is on board.
    assert rep["capsules"][0]["status"] == "AT_BASE"
    assert rep["capsules"][0]["delivered_time"] is not None
    # Payload signal (plant and controller): one capsule at most on board.
    tp, P = run.logs["logger_payload"]
    assert set(np.unique(P[:, 0])) == {0.0, 1.0}


def _retrieval_only(ground, **sup):
    base = short_scenario()
    return short_scenario(deploy=False,
                          faults=FaultSection(ground_capsules=ground,
                                              descent_offset=sup.pop(
                                                  "descent_offset", [0, 0])),
                          supervisor=dc.replace(base.supervisor, **sup))


@pytest.mark.slow
def test_capsule_missing_aborts_to_base():
    rep = mission_report(simulate_mission(_retrieval_only(
        [], max_retries=0, search_points=2)))
    assert rep["final_mode"] == Mode.ABORTED.name
    assert not rep["success"] and "not found" in rep["reason"]
    modes = _modes(rep)
    assert modes.index("SEARCH_CLIMB") < modes.index("SEARCH_PATTERN") < \
        modes.index("RETURN_TO_BASE") < modes.index("ABORTED")
    assert "DESCEND" not in modes


@pytest.mark.slow
def test_capsule_out_of_view_is_found_by_climbing():
    # Stored point (1.6, 1.8); capsule 2.4 m away: outside the 3 m view
    # (half-width 3 tan 30 = 1.73 m), inside the 5 m one (2.89 m).
    rep = mission_report(simulate_mission(_retrieval_only([[4.0, 1.8]])))
    modes = _modes(rep)
    assert modes.index("HOVER_CAMERA") < modes.index("SEARCH_CLIMB") < \
        modes.index("ALIGN")
    assert rep["success"], rep["reason"]


@pytest.mark.slow
def test_grasp_outside_zone_of_reach_is_refused_and_aborts():
    rep = mission_report(simulate_mission(_retrieval_only(
        [[2.0, 1.5]], max_retries=0, descent_offset=[0.3, 0.0])))
    assert rep["final_mode"] == Mode.ABORTED.name
    assert "zone of reach" in rep["reason"]
    c = rep["capsules"][0]
    assert c["zor_checks"][-1]["in_zone"] is False
    assert c["zor_checks"][-1]["distance"] > 0.12
    assert "GRASP" not in _modes(rep)


@pytest.mark.slow
def test_same_seed_same_mission_json(tmp_path):
    # The first 25 s (take-off, hover with the camera on, search climb):
    # noise, rendering and detection all in play.
    sc = dc.replace(_retrieval_only([], max_retries=0, search_points=1),
                    duration=25.0)
    a = write_mission_outputs(simulate_mission(sc), tmp_path / "a")
    b = write_mission_outputs(simulate_mission(sc), tmp_path / "b")
    assert a["mission.json"].read_text() == b["mission.json"].read_text()


def test_bad_input_names_the_field_before_any_output(tmp_path):
    from drake_quad.cli import main
    out = tmp_path / "out"
    assert main(["mission", "--scenario-text", "{release_height: 20}",
                 "--out", str(out)]) == 2
    assert not out.exists()
    with pytest.raises(ValueError, match="mission.survey_points\\[0\\]"):
        load_mission(overrides="{survey_points: [[1.0]]}")
    with pytest.raises(ValueError, match="mission.supervisor.dwell"):
        load_mission(overrides="{supervisor: {dwell: 1.0}}")
    with pytest.raises(ValueError, match="unknown field"):
        load_mission("mission", overrides="{sed: 1}")
    with pytest.raises(ValueError, match="mission.imu.sigma has 2"):
        load_mission(overrides="{imu: {sigma: [0.1, 0.1]}}")
    with pytest.raises(ValueError, match=r"mission.imu.bias\[2\]"):
        load_mission(overrides="{imu: {bias: [0.0, 0.0, 9.0]}}")
    # The shipped scenarios load.
    shipped, default = load_mission("mission"), MissionScenario()
    for f in ("survey_points", "release_height", "position_error", "seed",
              "cruise_altitude", "controller_rate", "camera_rate"):
        assert getattr(shipped, f) == getattr(default, f), f
    assert len(load_mission("mission_spread").survey_points) == 4


def test_fly_away_stops_with_a_named_numerical_fault():
    # A 10 m/s^2 gale on the x row: more than the 20 deg tilt limit can
    # hold (g tan 20 deg = 3.6 m/s^2), so the vehicle is blown away; the
    # guard stops the run and mission.json names the cause.
    sc = short_scenario(wind=WindSection(alpha=[0, 0, 0, 0, 10.0, 0],
                                         beta=[0.0] * 6))
    run = simulate_mission(sc, capture_frames=False)
    rep = mission_report(run)
    assert run.fault in ("diverged_position", "diverged_velocity",
                         "diverged_attitude")
    assert not rep["success"] and "numerical fault" in rep["reason"]
    assert rep["numerical_fault"]["cause"] == run.fault
    assert run.final_time < sc.duration
