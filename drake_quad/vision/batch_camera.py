"""The eye-in-hand cameras of a batch of N missions: one render scene per sample.

Rendering stays per sample: each sample's camera sees only its own field,
vehicle and capsules. :class:`BatchCameraVision` owns N scenes, each built by the single
mission's :func:`~drake_quad.vision.camera_scene.AddCameraScene` from that sample's
:class:`~drake_quad.vision.camera_scene.CameraSceneSpec` (lazily, at the sample's first
enabled camera tick: a sample whose camera never switches on never builds one;
:meth:`BatchCameraVision.release_scene` frees a finished sample's). At each
camera tick it poses the enabled samples' scenes from its inputs and runs their own
CapsuleVision update (``EvalUniquePeriodicDiscreteUpdate``), so a sample's outputs are
exactly those of its single mission's CapsuleVision for the same inputs.

Signals are component-major (drake_quad.plants.batch): entry i of sample j at i N + j.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
from pydrake.systems.framework import DiagramBuilder, EventStatus, LeafSystem

from drake_quad.vision.camera_scene import AddCameraScene, CameraSceneSpec
from drake_quad.vision.capsule_vision import (
    STATE_FRAMES, STATE_POSITION, STATE_SIZE, STATE_T_LAST, STATE_VALID, detection_age,
    initial_vision_state)


class _SampleScene:
    """One sample's camera scene (a Diagram of AddCameraScene with every input left to be
    fixed) and a scratch context. The scratch holds no state of the batch: every update
    sets its time, inputs and CapsuleVision state first."""

    def __init__(self, spec: CameraSceneSpec):
        t0 = time.perf_counter()
        b = DiagramBuilder()
        self.scene = AddCameraScene(b, spec)
        self.diagram = b.Build()
        self.context = self.diagram.CreateDefaultContext()
        sc = self.scene
        self._vehicle = sc.vehicle.GetMyMutableContextFromRoot(self.context)
        self._capsules = [c.GetMyMutableContextFromRoot(self.context) for c in sc.capsules]
        self._vision = sc.vision.GetMyMutableContextFromRoot(self.context)
        sc.vision.GetInputPort("enabled").FixValue(self._vision, [1.0])
        self.build_seconds = time.perf_counter() - t0

    def update(self, t: float, state, estimated_state, capsule_positions, x) -> np.ndarray:
        """CapsuleVision's periodic update at time ``t`` from its state ``x`` (enabled)."""
        sc = self.scene
        self.context.SetTime(t)
        sc.vehicle.get_input_port(0).FixValue(self._vehicle, state)
        for i, (geom, ctx) in enumerate(zip(sc.capsules, self._capsules)):
            geom.get_input_port(0).FixValue(ctx, capsule_positions[3 * i:3 * i + 3])
        sc.vision.GetInputPort("state").FixValue(self._vision, estimated_state)
        self._vision.SetDiscreteState(x)
        return sc.vision.EvalUniquePeriodicDiscreteUpdate(
            self._vision).get_vector(0).CopyToVector()


class BatchCameraVision(LeafSystem):
    """N samples' CapsuleVision, each on its own render scene.

    .. pydrake_system::

        name: BatchCameraVision
        input_ports:
        - state
        - estimated_state
        - capsule_positions
        - enabled (optional)
        output_ports:
        - capsule_position_W
        - valid
        - age

    ``state`` (12 N): the TRUE states (thesis 3.4 order), which pose each sample's vehicle
    geometry; ``estimated_state`` (12 N): the state estimates (the landing ADRC's) that
    CapsuleVision projects with; ``capsule_positions`` (3 n_capsules N): entry 3 i + k of
    sample j (coordinate k of capsule i's base centre p_WS, SensorCapsules'
    ``capsule_i_position``) at (3 i + k) N + j; ``enabled`` (N, > 0.5 = on; disconnected:
    all on). Outputs as CapsuleVision's, per sample: ``capsule_position_W`` (3 N),
    ``valid`` (N), ``age`` (N). All component-major (module doc).

    The discrete state is N CapsuleVision states (STATE_SIZE N, component-major); the
    periodic update (CapsuleVision's: period 1 / camera.rate_hz, offset 0) renders only
    the enabled samples. ``specs[j]``: sample j's scene; every sample needs the same
    camera rate and number of capsules. The scenes' contexts are scratch (every update
    sets their time, inputs and CapsuleVision state first), so several contexts of this
    system give independent results, but not from concurrent threads.
    """

    def __init__(self, specs: Sequence[CameraSceneSpec]):
        super().__init__()
        specs = list(specs)
        if not specs or not all(isinstance(s, CameraSceneSpec) for s in specs):
            raise ValueError("specs must be a non-empty sequence of CameraSceneSpec")
        rates = {s.camera.rate_hz for s in specs}
        caps = {s.n_capsules for s in specs}
        if len(rates) != 1:
            raise ValueError(f"specs: every sample needs the same camera.rate_hz, got "
                             f"{sorted(rates)}")
        if len(caps) != 1:
            raise ValueError(f"specs: every sample needs the same n_capsules, got "
                             f"{sorted(caps)}")
        self._specs = specs
        self._n = n = len(specs)
        self._n_caps = caps.pop()
        self._scenes: list[_SampleScene | None] = [None] * n
        self._state = self.DeclareVectorInputPort("state", 12 * n)
        self._estimate = self.DeclareVectorInputPort("estimated_state", 12 * n)
        self._capsules = self.DeclareVectorInputPort("capsule_positions",
                                                     3 * self._n_caps * n)
        self._enabled = self.DeclareVectorInputPort("enabled", n)
        init = np.repeat(initial_vision_state()[:, None], n, axis=1)
        self._xd = self.DeclareDiscreteState(init.reshape(-1))
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / specs[0].camera.rate_hz, 0.0,
                                                self._update)
        xd = {self.xd_ticket()}
        self.DeclareVectorOutputPort(
            "capsule_position_W", 3 * n,
            lambda c, o: o.SetFromVector(self._x(c)[STATE_POSITION].reshape(-1)),
            prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort(
            "valid", n, lambda c, o: o.SetFromVector(self._x(c)[STATE_VALID]),
            prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort(
            "age", n, lambda c, o: o.SetFromVector(
                detection_age(self._x(c)[STATE_T_LAST], c.get_time())),
            prerequisites_of_calc={self.xd_ticket(), self.time_ticket()})

    @property
    def num_samples(self) -> int:
        return self._n

    def _x(self, context) -> np.ndarray:
        """The (STATE_SIZE, N) view of the discrete state."""
        return context.get_discrete_state(self._xd).value().reshape(STATE_SIZE, self._n)

    def _enabled_mask(self, context) -> np.ndarray:
        if not self._enabled.HasValue(context):
            return np.ones(self._n, dtype=bool)
        return self._enabled.Eval(context) > 0.5

    def _update(self, context, discrete_state):
        x = self._x(context).copy()
        on = np.flatnonzero(self._enabled_mask(context))
        if on.size == 0:
            discrete_state.get_mutable_vector(self._xd).SetFromVector(x.reshape(-1))
            return EventStatus.DidNothing()
        n = self._n
        S = self._state.Eval(context).reshape(12, n)
        E = self._estimate.Eval(context).reshape(12, n)
        C = self._capsules.Eval(context).reshape(3 * self._n_caps, n)
        t = context.get_time()
        for j in on:
            x[:, j] = self.scene(j).update(t, S[:, j], E[:, j], C[:, j], x[:, j])
        discrete_state.get_mutable_vector(self._xd).SetFromVector(x.reshape(-1))
        return EventStatus.Succeeded()

    # -- per-sample access -----------------------------------------------------------------
    def scene(self, j: int) -> _SampleScene:
        """Sample j's render scene (built at the first call)."""
        if not (0 <= j < self._n):
            raise ValueError(f"sample index j = {j!r}; allowed: 0 <= j < {self._n}")
        if self._scenes[j] is None:
            self._scenes[j] = _SampleScene(self._specs[j])
        return self._scenes[j]

    def release_scene(self, j: int) -> None:
        """Frees sample j's scene (e.g. once the sample has finished: a realistic field's
        scene holds about 125 MB after its first render). Its CapsuleVision state stays in
        the batch's context; an enabled tick later builds the scene again (the same
        field, seed and layout: the same images)."""
        if not (0 <= j < self._n):
            raise ValueError(f"sample index j = {j!r}; allowed: 0 <= j < {self._n}")
        self._scenes[j] = None

    def scene_built(self, j: int) -> bool:
        """True once sample j's scene exists (its camera has been on at a tick)."""
        return self._scenes[j] is not None

    def frames_rendered(self, context, j: int) -> int:
        """Frames sample j's CapsuleVision has evaluated (each one a render), as
        CapsuleVision.frames_processed (the mission report's camera_frames_rendered)."""
        if not (0 <= j < self._n):
            raise ValueError(f"sample index j = {j!r}; allowed: 0 <= j < {self._n}")
        return int(self._x(context)[STATE_FRAMES, j])


def capsule_positions_vector(positions) -> np.ndarray:
    """``capsule_positions`` (3 n_capsules N) from an (N, n_capsules, 3) array of p_WS."""
    p = np.asarray(positions, dtype=float)
    if p.ndim != 3 or p.shape[2] != 3:
        raise ValueError(f"positions must be (N, n_capsules, 3), got shape {p.shape}")
    return p.reshape(p.shape[0], -1).T.reshape(-1)


__all__ = ["BatchCameraVision", "capsule_positions_vector"]
