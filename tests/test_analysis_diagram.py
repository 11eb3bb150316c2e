"""MakeClosedLoopDiagram: names, wiring, event sources; the true-disturbance
monitor against Eq 3.12/3.16 closed forms; logs round-trip."""

import math

import numpy as np
import pytest

from drake_quad.experiments.disturbance import TotalDisturbanceMonitor
from drake_quad.analysis.logging import SimulationLog
from drake_quad.experiments.diagrams import MakeClosedLoopDiagram
from drake_quad.plants import PlantConfig
from drake_quad.experiments import load_scenario
from drake_quad.scenario.catalog import scenario_file

BASE = {"plant", "mixer", "reference", "controller", "true_disturbance",
        "logger_state", "logger_U", "logger_rotor_speeds", "logger_saturated",
        "logger_true_disturbance", "logger_reference"}
EXTRA = {
    "backstepping_plant_a": set(),
    "backstepping_plant_b": {"wind"},
    "capsule_drop": {"payload_schedule", "logger_payload"},
    "capsule_pickup": {"payload_schedule", "ground_coupling"},
    "adrc_plant_a": {"logger_estimated_state", "logger_total_disturbance"},
    "adrc_plant_b_wind": {"wind", "ground_coupling"},
    "adrc_landing": {"sensor_noise", "logger_estimated_state"},
    "arm_pd": {"arm", "arm_controller", "arm_reference", "logger_arm_state"},
}


def _diagram(name, text=None):
    s = load_scenario(scenario_file(name), scenario_text=text)
    return s, MakeClosedLoopDiagram(s)


@pytest.mark.parametrize("name", sorted(EXTRA))
def test_subsystems_are_named_like_the_simulink_figure(name):
    _, d = _diagram(name)
    names = {s.get_name() for s in d.GetSystems()}
    assert BASE | EXTRA[name] <= names, (BASE | EXTRA[name]) - names
    outputs = {d.get_output_port(i).get_name()
               for i in range(d.num_output_ports())}
    assert {"plant.state", "mixer.U", "controller.U_command",
            "true_disturbance.total_disturbance"} <= outputs
    if name == "adrc_plant_a":
        assert "controller.total_disturbance" in outputs


def test_wiring_and_event_sources():
    s, d = _diagram("capsule_pickup")
    ctx = d.CreateDefaultContext()
    plant = d.GetSubsystemByName("plant")
    pc = plant.GetMyContextFromRoot(ctx)
    for t, force, attached in ((0.5, -0.98, 0.0), (1.5, 0.0, 1.0)):
        ctx.SetTime(t)
        f = plant.GetInputPort("external_force").Eval(pc)
        assert f.tolist() == [0.0, 0.0, force]         # Eq 6.1
        assert plant.GetInputPort("payload_attached").Eval(pc)[0] == attached
    # The plant's U is the mixer's output, not the raw command.
    mixer = d.GetSubsystemByName("mixer")
    mc = mixer.GetMyContextFromRoot(ctx)
    assert np.allclose(plant.GetInputPort("U").Eval(pc),
                       mixer.GetOutputPort("U").Eval(mc))
    # The controller sees the noisy measurement when sensor_noise is on.
    s, d = _diagram("adrc_landing")
    ctx = d.CreateDefaultContext()
    ctrl = d.GetSubsystemByName("controller")
    noise = d.GetSubsystemByName("sensor_noise")
    assert np.allclose(
        ctrl.GetInputPort("state").Eval(ctrl.GetMyContextFromRoot(ctx)),
        noise.GetOutputPort("measured_state").Eval(
            noise.GetMyContextFromRoot(ctx)))
    # The landing reference's altitude block is Eq 4.85 with its rates.
    ref = d.GetSubsystemByName("reference")
    ctx.SetTime(1.0)
    r = ref.get_output_port().Eval(ref.GetMyContextFromRoot(ctx))
    E, D = 1.0, 2.031                          # exp(-5*1 + 5), 1 + E + gamma
    assert r[9] == pytest.approx(5.0 - 5.0 / D, abs=1e-4)
    assert r[10] == pytest.approx(-5.0 * 5.0 * E / D ** 2, abs=1e-3)


def test_monitor_matches_the_closed_form_of_plant_a():
    cfg = PlantConfig(model="A", ground_contact=False)
    q = cfg.quad
    m = TotalDisturbanceMonitor(config=cfg)
    ctx = m.CreateDefaultContext()
    x = np.zeros(12)
    x[[0, 1, 2, 3, 5, 6]] = [0.1, 0.3, -0.05, -0.2, 0.4, 5.0]
    U = [17.0, 0.2, -0.1, 0.01]
    m.GetInputPort("state").FixValue(ctx, x)
    m.GetInputPort("U").FixValue(ctx, U)
    m.GetInputPort("Omega_r").FixValue(ctx, [0.0])
    f = m.GetOutputPort("total_disturbance").Eval(ctx)
    dphi, dth, dpsi = 0.3, -0.2, 0.4
    # Eq 3.12 without the input terms, Eq 3.16 z-up.
    assert f[0] == pytest.approx((q.Iyy - q.Izz) / q.Ixx * dth * dpsi)
    assert f[1] == pytest.approx((q.Izz - q.Ixx) / q.Iyy * dphi * dpsi)
    assert f[2] == pytest.approx((q.Ixx - q.Iyy) / q.Izz * dphi * dth)  # a5
    assert f[3] == pytest.approx(-q.gravity)
    # x, y: what the thrust's horizontal part leaves (the position ESOs'
    # disturbance): nothing on Plant A without wind; x'' itself is the
    # thrust's x acceleration (Eq 3.16, psi = 0).
    ax = U[0] / q.mass * math.cos(0.1) * math.sin(-0.05)
    acc = m.GetOutputPort("acceleration").Eval(ctx)
    assert acc[4] == pytest.approx(ax)
    assert f[4] == pytest.approx(0.0, abs=1e-12)
    assert f[5] == pytest.approx(0.0, abs=1e-12)
    # With the command connected, a saturation shortfall is disturbance.
    m.GetInputPort("U_command").FixValue(ctx, [17.0, 0.2, -0.1, 0.02])
    f2 = m.GetOutputPort("total_disturbance").Eval(ctx)
    assert f2[2] - f[2] == pytest.approx(-0.01 / q.Izz)


def test_log_round_trip(tmp_path):
    log = SimulationLog(t=np.linspace(0, 1, 5),
                        signals={"state": np.arange(60.0).reshape(5, 12),
                                 "U": np.ones((5, 4))})
    log.save_npz(tmp_path / "l.npz")
    back = SimulationLog.load_npz(tmp_path / "l.npz")
    assert np.array_equal(back["state"], log["state"])
    assert back.channel("state", "z").tolist() == log["state"][:, 6].tolist()
    log.save_csv(tmp_path / "l.csv")
    rows = (tmp_path / "l.csv").read_text().splitlines()
    assert len(rows) == 6 and rows[0].split(",")[-1] == "U.U4"


def test_monitor_x_y_disturbance_is_the_wind_on_plant_b():
    # At rest in hover attitude (no drag, no coupling), the x/y disturbance
    # is the Eq 3.26 wind's x/y rows; it is the one definition,
    # control.adrc_law.true_total_disturbance.
    from drake_quad.control.adrc_law import true_total_disturbance
    cfg = PlantConfig(model="B", ground_contact=False)
    m = TotalDisturbanceMonitor(config=cfg)
    ctx = m.CreateDefaultContext()
    x = np.zeros(12)
    x[6] = 3.0
    U = [19.62, 0.0, 0.0, 0.0]
    wind = [0.0, 0.0, 0.0, 0.05, 0.3, -0.2]
    m.GetInputPort("state").FixValue(ctx, x)
    m.GetInputPort("U").FixValue(ctx, U)
    m.GetInputPort("wind").FixValue(ctx, wind)
    f = m.GetOutputPort("total_disturbance").Eval(ctx)
    assert f[4] == pytest.approx(0.3) and f[5] == pytest.approx(-0.2)
    np.testing.assert_allclose(f, true_total_disturbance(
        x, U, cfg, wind=wind, Omega_r=None), atol=1e-12)
