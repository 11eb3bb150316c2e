"""The sampled controllers compute their law once per tick, only when an
output asks for it: the closed loop is the same as with the law
computed in the tick's update (a reference system built here from the same
law functions), and in the mission the controller that does not fly costs
no law evaluations."""

import numpy as np
import pytest
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

import drake_quad.control.adrc as adrc_module
import drake_quad.control.backstepping as bs_module
import drake_quad.plants.mixer as mixer_module
from drake_quad.control import (
    AdrcController, AdrcGains, BacksteppingController, BacksteppingGains,
    LandingAdrcGains, make_reference)
from drake_quad.control.adrc_law import adrc_law, applied_virtual_controls
from drake_quad.control.backstepping import backstepping_law
from drake_quad.control.eso import (
    discretize_eso, eso_matrices, initial_eso_state)
from drake_quad.control.model import ControllerModel
from drake_quad.mission.diagram import MakeMissionDiagram, \
    SetMissionInitialState
from drake_quad.mission.resolve import resolve_mission
from drake_quad.mission.supervisor.modes import ControllerMode
from drake_quad.mission.scenario import short_scenario
from drake_quad.plants import PlantConfig, hover_state
from closed_loop import reference_loop, simulate_fixed_step

PERIOD = 0.01
CFG = PlantConfig(model="B", payload_attached=False)


class EagerAdrc(LeafSystem):
    """Reference: the ADRC of Eq 4.66/4.76 + 4.67/4.83 with its law
    computed in every tick's update (the eager formulation), ESO
    driven by the applied U."""

    def __init__(self, landing):
        super().__init__()
        self.gains, self.landing = AdrcGains(), landing
        self.model = ControllerModel.from_plant_config(CFG)
        A, By, Bv, self.layout = eso_matrices(self.gains, landing)
        self.Ad, self.Bd = discretize_eso(A, By, Bv, PERIOD)
        self.n = self.layout.size
        self._x = self.DeclareVectorInputPort("state", 12)
        self._r = self.DeclareVectorInputPort("reference", 18)
        self._u = self.DeclareVectorInputPort("U_applied", 4)
        self.DeclareDiscreteState(BasicVector(np.r_[
            np.zeros(self.n), self.model.m * self.model.g, 0.0, 0.0, 0.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(PERIOD, 0.0, self._update)
        self.DeclareVectorOutputPort(
            "U_command", 4, lambda c, o: o.SetFromVector(
                c.get_discrete_state(0).value()[self.n:]),
            prerequisites_of_calc={self.xd_ticket()})

    def _update(self, context, xd):
        vec = context.get_discrete_state(0).value()
        eso = vec[:self.n]
        x = self._x.Eval(context).tolist()
        ref = self._r.Eval(context).tolist()
        U, _, _ = adrc_law(x, ref, eso.tolist(), self.layout, self.model,
                           self.gains, landing=self.landing,
                           use_position_loop=True,
                           acceleration_feedforward=True)
        v = applied_virtual_controls(x, self._u.Eval(context), eso,
                                     self.layout, self.model,
                                     landing=self.landing is not None)
        y = [x[0], x[2], x[4], x[6]]
        eso_next = self.Ad @ eso + self.Bd @ np.array(y + list(v))
        xd.get_mutable_vector(0).SetFromVector(np.r_[eso_next, list(U)])


class EagerBackstepping(LeafSystem):
    """Reference: backstepping (Eq 4.59-4.62 + 4.44/4.45) with its law
    computed in every tick's update."""

    def __init__(self):
        super().__init__()
        self.gains = BacksteppingGains()
        self.model = ControllerModel.from_plant_config(CFG)
        self._x = self.DeclareVectorInputPort("state", 12)
        self._r = self.DeclareVectorInputPort("reference", 18)
        self._w = self.DeclareVectorInputPort("Omega_r", 1)
        self.DeclareDiscreteState(BasicVector(
            [self.model.m * self.model.g, 0.0, 0.0, 0.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(PERIOD, 0.0, self._update)
        self.DeclareInitializationDiscreteUpdateEvent(self._update)
        self.DeclareVectorOutputPort(
            "U_command", 4, lambda c, o: o.SetFromVector(
                c.get_discrete_state(0).value()),
            prerequisites_of_calc={self.xd_ticket()})

    def _update(self, context, xd):
        U, _ = backstepping_law(
            self._x.Eval(context).tolist(), self._r.Eval(context).tolist(),
            self.model, self.gains, use_position_loop=True,
            Omega_r=self._w.Eval(context)[0])
        xd.get_mutable_vector(0).SetFromVector(list(U))


def _fly(controller, *, kind, T=4.0):
    """Plant B -> mixer (U_applied / Omega_r fed back as in the mission)
    -> ``controller``, a step in x, y, z from hover at 1 m; the true state
    logged every 10 ms."""
    b, plant, mixer, ctrl = reference_loop(
        controller, reference=make_reference(z=1.6, x=0.8, y=-0.5), cfg=CFG)
    if kind == "adrc":
        b.Connect(mixer.GetOutputPort("U"), ctrl.GetInputPort("U_applied"))
    else:
        b.Connect(mixer.GetOutputPort("Omega_r"),
                  ctrl.GetInputPort("Omega_r"))
    log = LogVectorOutput(plant.GetOutputPort("state"), b, PERIOD)
    d = b.Build()
    ctx = d.CreateDefaultContext()
    x0 = hover_state(1.0)
    plant.GetMyMutableContextFromRoot(ctx).SetContinuousState(x0)
    if kind == "adrc":
        c = ctrl.GetMyMutableContextFromRoot(ctx)
        v = c.get_discrete_state(0).CopyToVector()
        eso = initial_eso_state(eso_matrices(
            AdrcGains(), LandingAdrcGains())[3], x0)
        v[:eso.size] = eso
        c.SetDiscreteState(0, v)
    simulate_fixed_step(d, ctx, T, step=0.002)
    return log.FindLog(ctx).data().T


@pytest.mark.parametrize("kind", ["adrc", "backstepping"])
def test_lazy_law_flies_the_same_trajectory_as_the_law_in_the_update(kind):
    if kind == "adrc":
        fast = AdrcController(plant_config=CFG, landing=LandingAdrcGains(),
                              period=PERIOD)
        ref = EagerAdrc(LandingAdrcGains())
    else:
        fast = BacksteppingController(plant_config=CFG, period=PERIOD)
        ref = EagerBackstepping()
    a = _fly(fast, kind=kind)
    r = _fly(ref, kind=kind)
    assert a.shape == r.shape
    # The step is flown (not a trivial hover) ...
    assert r[-1, 8] == pytest.approx(0.8, abs=0.15)
    assert r[-1, 6] - 1.0 > 0.5 * (1.6 - 1.0)
    # ... and identically (same law functions, same samples).
    np.testing.assert_allclose(a, r, rtol=0.0, atol=1e-9)


def test_mission_evaluates_only_the_flying_controllers_law(monkeypatch):
    # Count the real law (and mixing) calls over the first 15 s of the
    # short mission against the ticks each controller flies (the logged
    # controller_mode, Fig 5.1: backstepping from the take-off, the landing
    # ADRC over the release). At most one law per 10 ms tick (the eager
    # formulation runs both laws at every tick and the mixer at every
    # integrator stage).
    counts = {"bs": 0, "adrc": 0, "mix": 0}

    def counted(key, fn):
        def wrapper(*a, **k):
            counts[key] += 1
            return fn(*a, **k)
        return wrapper

    monkeypatch.setattr(bs_module, "backstepping_law",
                        counted("bs", bs_module.backstepping_law))
    monkeypatch.setattr(adrc_module, "adrc_law",
                        counted("adrc", adrc_module.adrc_law))
    monkeypatch.setattr(mixer_module, "rotor_speeds_from_U",
                        counted("mix", mixer_module.rotor_speeds_from_U))
    r = resolve_mission(short_scenario())
    d = MakeMissionDiagram(r)
    sim = Simulator(d)
    ApplySimulatorConfig(r.run.simulator, sim)
    ctx = sim.get_mutable_context()
    SetMissionInitialState(d, ctx, r)
    T = 15.0
    sim.AdvanceTo(T)
    ticks = round(T / r.controllers.period) + 1
    log = d.GetSubsystemByName("logger_controller_mode").FindLog(ctx)
    modes = log.data()[0]
    # [s] time each controller flies (the logger samples every log period).
    flying = {key: np.count_nonzero(modes == mode) * r.run.log_period
              for key, mode in (("bs", ControllerMode.FLIGHT),
                                ("adrc", ControllerMode.LANDING_ADRC))}
    assert flying["bs"] > 5.0 and flying["adrc"] > 1.0
    for key in ("bs", "adrc"):
        assert counts[key] >= 0.9 * flying[key] / r.controllers.period
    assert counts["bs"] + counts["adrc"] <= ticks + 2
    stages = sim.get_integrator().get_num_derivative_evaluations()
    assert stages > 2 * ticks
    # Once per change of the applied command (controller or supervisor
    # tick), not per integrator stage.
    assert counts["mix"] <= 2 * ticks
