"""The ADRC as Drake C++ systems (no Python at run time).

- :class:`FastAdrcController`: the thesis law (:func:`adrc_law`, the ESO of
  :func:`eso_matrices`) evaluated once on symbolic Variables; Drake's
  ``SymbolicVectorSystem`` then evaluates the expressions in C++.
- :class:`LinearAdrcController`: the whole ADRC (ESO + law, position loop
  linearised at hover, 20 deg saturation) with a constant b0 as one C++
  ``LinearSystem``.

Both expose the ports of :class:`AdrcController` (``state``, ``reference``
-> ``U_command``, ``estimated_state``, ``total_disturbance``,
``attitude_setpoint``). ``SymbolicVectorSystem`` has one input port, so it
is wrapped in a small Diagram with a Multiplexer in front; it has state (a
stateless one inside a diagram with continuous state aborts the whole
simulation). The closed
loops that time them are the benchmark's (``control/benchmarks.py``).
"""

from __future__ import annotations

import numpy as np
from pydrake.symbolic import MakeVectorVariable
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Demultiplexer, LinearSystem, MatrixGain, Multiplexer, Saturation,
    SymbolicVectorSystem, ZeroOrderHold)

from drake_quad.checks.ranges import check_range
from drake_quad.control.adrc import AdrcController
from drake_quad.control.adrc_law import adrc_law
from drake_quad.control.eso import (
    eso_matrices, estimated_state_and_disturbance)
from drake_quad.control.gains import AdrcGains, LandingAdrcGains
from drake_quad.control.model import ControllerModel
from drake_quad.control.reference import ACTUATED, REFERENCE_SIZE, STATE_INDEX
from drake_quad.plants.quadrotor import PlantConfig
from drake_quad.plants.state import QuadrotorState


class FastAdrcController(Diagram):
    """:class:`AdrcController` as a C++ SymbolicVectorSystem (same law).

    .. pydrake_system::

        name: FastAdrcController
        input_ports:
        - state
        - reference
        output_ports:
        - U_command
        - estimated_state
        - total_disturbance
        - attitude_setpoint

    Ports, options and defaults as :class:`AdrcController`. ``period`` None:
    identical to ``AdrcController(period=None)``. ``period`` > 0: the law's
    output (U, v, set-points) passes a C++ ZeroOrderHold and the continuous
    ESO integrates the held v (a discrete SymbolicVectorSystem aborts in a
    continuous diagram, so the ESO stays continuous; with the measurement
    continuous instead of sampled this differs from ``AdrcController``'s
    exact-ZOH update by O(period)).
    """

    def __init__(self, *, plant_config: PlantConfig | None = None,
                 gains: AdrcGains | None = None,
                 landing: LandingAdrcGains | None = None,
                 use_position_loop: bool = True,
                 period: float | None = 0.001,
                 acceleration_feedforward: bool = True,
                 initial_state=None):
        super().__init__()
        # The Python system validates the arguments and holds the defaults.
        ref_sys = AdrcController(
            plant_config=plant_config, gains=gains, landing=landing,
            use_position_loop=use_position_loop, period=period,
            acceleration_feedforward=acceleration_feedforward,
            initial_state=initial_state)
        self.period = period
        self._ref_sys = ref_sys
        model = ControllerModel.from_plant_config(ref_sys.plant_config)
        A, By, Bv, layout = eso_matrices(ref_sys.gains, landing)
        self.layout = layout
        n = layout.size
        n_held = 0 if period is None else 4
        u = MakeVectorVariable(12 + REFERENCE_SIZE + n_held, "u")
        xm, ref = list(u[:12]), list(u[12:12 + REFERENCE_SIZE])
        z = MakeVectorVariable(n, "z")
        eso = list(z)
        U, v, att = adrc_law(
            xm, ref, eso, layout, model, ref_sys.gains, landing=landing,
            use_position_loop=use_position_loop,
            acceleration_feedforward=acceleration_feedforward)
        s = QuadrotorState(np.array(xm, dtype=object))
        y = [s.phi, s.theta, s.psi, s.z]   # the ESOs' measured outputs
        est, dist = estimated_state_and_disturbance(xm, eso, layout)
        # Discrete: the ESO integrates the *held* virtual control (fed back
        # from the zero-order hold), as the plant feels the held U.
        v_eso = list(v) if period is None else list(u[12 + REFERENCE_SIZE:])
        with np.errstate(invalid="ignore"):  # numpy on Expression arrays
            dyn = A.dot(np.array(eso)) + By.dot(np.array(y)) \
                + Bv.dot(np.array(v_eso))
        out = list(U) + list(v) + list(att) + list(est) + list(dist)
        svs = SymbolicVectorSystem(state=z, input=u, dynamics=dyn,
                                   output=np.array(out))
        b = DiagramBuilder()
        self.law = b.AddNamedSystem("adrc_law", svs)
        mux = b.AddNamedSystem("inputs", Multiplexer(
            [12, REFERENCE_SIZE] + ([4] if period else [])))
        b.Connect(mux.get_output_port(), svs.get_input_port())
        b.ExportInput(mux.get_input_port(0), "state")
        b.ExportInput(mux.get_input_port(1), "reference")
        if period is None:
            demux = b.AddNamedSystem("outputs", Demultiplexer([4, 4, 2, 12, 6]))
            b.Connect(svs.get_output_port(), demux.get_input_port())
        else:
            split = b.AddNamedSystem("split", Demultiplexer([10, 18]))
            b.Connect(svs.get_output_port(), split.get_input_port())
            zoh = b.AddNamedSystem("zero_order_hold", ZeroOrderHold(
                period, 10))
            b.Connect(split.get_output_port(0), zoh.get_input_port())
            hold_demux = b.AddNamedSystem("held", Demultiplexer([4, 4, 2]))
            b.Connect(zoh.get_output_port(), hold_demux.get_input_port())
            b.Connect(hold_demux.get_output_port(1), mux.get_input_port(2))
            est_demux = b.AddNamedSystem("estimates", Demultiplexer([12, 6]))
            b.Connect(split.get_output_port(1), est_demux.get_input_port())
            self.zoh = zoh
            self._zoh_x0 = np.array([model.m * model.g] + [0.0] * 9)
        if period is None:
            b.ExportOutput(demux.get_output_port(0), "U_command")
            b.ExportOutput(demux.get_output_port(3), "estimated_state")
            b.ExportOutput(demux.get_output_port(4), "total_disturbance")
            b.ExportOutput(demux.get_output_port(2), "attitude_setpoint")
        else:
            b.ExportOutput(hold_demux.get_output_port(0), "U_command")
            b.ExportOutput(est_demux.get_output_port(0), "estimated_state")
            b.ExportOutput(est_demux.get_output_port(1), "total_disturbance")
            b.ExportOutput(hold_demux.get_output_port(2), "attitude_setpoint")
        b.BuildInto(self)

    def SetInitialEstimate(self, root_context, state,
                           total_disturbance=None) -> None:
        """ESO estimates ``state`` (12) and ``total_disturbance`` (4); the
        hold (discrete) starts at the hover thrust."""
        ctx = self.law.GetMyMutableContextFromRoot(root_context)
        ctx.SetContinuousState(self._ref_sys.initial_eso_state(
            np.asarray(state, float), total_disturbance))
        if self.period is not None:
            self.zoh.GetMyMutableContextFromRoot(root_context) \
                .SetDiscreteState(0, self._zoh_x0)


def linear_adrc_matrices(*, plant_config: PlantConfig | None = None,
                         gains: AdrcGains | None = None,
                         landing: LandingAdrcGains | None = None,
                         use_position_loop: bool = True,
                         acceleration_feedforward: bool = True,
                         nominal_yaw: float = 0.0):
    """Matrices of the linear ADRC (constant nominal b0 per channel).

    Returns ``(K_pos, A, B, C, D, layout)``:

    - ``K_pos`` (2 x 30): [state; reference] -> the unbounded roll/pitch
      set-points of Eq 4.44-4.45 linearised at hover (a_T = g, the thrust
      acceleration U1/m at hover) and at yaw ``nominal_yaw`` (the rotation
      of Eq 4.44 frozen there).
    - ``A, B, C, D``: the ESO bank (Eq 4.66, or 4.76 on the altitude with
      ``landing``) with the law (Eq 4.67 + PD 4.83) substituted for v, on
      the input [state (12); reference (18); bounded set-points (2)] and
      the output [U_command (4); estimated_state (12);
      total_disturbance (6)].

    b0 is the nominal, constant one: l/Ixx, l/Iyy, 1/Izz, 1/m (the
    altitude's cos(phi)cos(theta) G(z) taken at level hover out of ground
    effect). The ESO absorbs the mismatch as part of the total disturbance
    F, which is the ADRC idea (Section 4.3); :class:`AdrcController` keeps
    the state-dependent b0 of the thesis.
    """
    plant_config = PlantConfig() if plant_config is None else plant_config
    gains = AdrcGains() if gains is None else gains
    if not isinstance(gains, AdrcGains):
        raise ValueError(f"gains must be AdrcGains, got "
                         f"{type(gains).__name__}")
    if landing is not None and not isinstance(landing, LandingAdrcGains):
        raise ValueError(f"landing must be LandingAdrcGains or None, got "
                         f"{type(landing).__name__}")
    check_range("nominal_yaw", nominal_yaw, -np.pi, np.pi, unit="rad")
    model = ControllerModel.from_plant_config(plant_config)
    A_eso, By, Bv, layout = eso_matrices(gains, landing)
    n = layout.size
    ff = 1.0 if acceleration_feedforward else 0.0
    n_in = 12 + REFERENCE_SIZE + 2
    ref0 = 12  # reference columns start here
    att0 = 12 + REFERENCE_SIZE  # bounded set-point columns
    # Eq 4.45 then Eq 4.44 inverted (z-up) with a_T = g, psi = nominal.
    K_pos = np.zeros((2, 12 + REFERENCE_SIZE))
    s, c = np.sin(nominal_yaw), np.cos(nominal_yaw)
    a_rows = np.zeros((2, 12 + REFERENCE_SIZE))  # (ax, ay)
    for row, (ch, kp, kd) in enumerate((("x", gains.k1_x, gains.k2_x),
                                        ("y", gains.k1_y, gains.k2_y))):
        i, j = STATE_INDEX[ch], ref0 + 3 * (4 + row)
        a_rows[row, j + 2] = 1.0
        a_rows[row, j] += kp
        a_rows[row, i] -= kp
        a_rows[row, j + 1] += kd
        a_rows[row, i + 1] -= kd
    K_pos[0] = (s * a_rows[0] - c * a_rows[1]) / model.g
    K_pos[1] = (c * a_rows[0] + s * a_rows[1]) / model.g
    # v = Vz eso + Vu u  (Eq 4.67 + PD 4.83 per channel).
    Vz = np.zeros((4, n))
    Vu = np.zeros((4, n_in))
    ref_col = {"phi": 0, "theta": 3, "psi": 6, "z": 9}
    for k, ch in enumerate(ACTUATED):
        if ch == "z" and landing is not None:
            k1, k2 = landing.k1, landing.k2
        else:
            k1, k2 = gains.pd_gains(ch)
        Vz[k, layout.value(ch)] = -k1
        Vz[k, layout.rate(ch)] = -k2
        Vz[k, layout.disturbance(ch)] = -1.0
        if use_position_loop and ch in ("phi", "theta"):
            Vu[k, att0 + (0 if ch == "phi" else 1)] = k1
        else:
            j = ref0 + ref_col[ch]
            Vu[k, j] = k1
            Vu[k, j + 1] = k2
            Vu[k, j + 2] = ff
    Cy = np.zeros((4, n_in))
    for k, ch in enumerate(ACTUATED):
        Cy[k, STATE_INDEX[ch]] = 1.0
    A = A_eso + Bv @ Vz
    B = By @ Cy + Bv @ Vu
    # U = v / b0 with U ordered (U1, U2, U3, U4) = (z, phi, theta, psi).
    b0 = [model.l / model.Ixx, model.l / model.Iyy, 1.0 / model.Izz,
          1.0 / model.m]
    order = (3, 0, 1, 2)
    CU = np.array([Vz[k] / b0[k] for k in order])
    DU = np.array([Vu[k] / b0[k] for k in order])
    C_est = np.zeros((12, n))
    D_est = np.zeros((12, n_in))
    for i in range(12):
        D_est[i, i] = 1.0
    C_dist = np.zeros((6, n))
    for k, ch in enumerate(ACTUATED):
        i = STATE_INDEX[ch]
        D_est[i, i] = D_est[i + 1, i + 1] = 0.0
        C_est[i, layout.value(ch)] = 1.0
        C_est[i + 1, layout.rate(ch)] = 1.0
        C_dist[k, layout.disturbance(ch)] = 1.0
    C = np.vstack([CU, C_est, C_dist])
    D = np.vstack([DU, D_est, np.zeros((6, n_in))])
    return K_pos, A, B, C, D, layout


class LinearAdrcController(Diagram):
    """Linear ADRC (constant nominal b0) entirely in Drake's C++: one
    ``LinearSystem`` for ESO + law, a ``MatrixGain`` and a ``Saturation``
    for the position loop. No Python at run time.

    .. pydrake_system::

        name: LinearAdrcController
        input_ports:
        - state
        - reference
        output_ports:
        - U_command
        - estimated_state
        - total_disturbance
        - attitude_setpoint

    Ports as :class:`AdrcController` (continuous, ``period=None``). The
    differences from it, all in the law and none in the ESO: b0 is the
    constant hover value of each channel (see
    :func:`linear_adrc_matrices`), and the position loop of Eq 4.44 uses
    a_T = g and the rotation at ``nominal_yaw`` instead of the measured U1/m
    and psi; the set-points are still bounded to ``gains.max_tilt``.
    ``tests/test_control_fast.py`` bounds the trajectory difference from
    the faithful controller.
    """

    def __init__(self, *, plant_config: PlantConfig | None = None,
                 gains: AdrcGains | None = None,
                 landing: LandingAdrcGains | None = None,
                 use_position_loop: bool = True,
                 acceleration_feedforward: bool = True,
                 nominal_yaw: float = 0.0,
                 initial_state=None):
        super().__init__()
        # The Python controller validates the arguments and knows the ESO
        # layout and its initial state.
        ref_sys = AdrcController(
            plant_config=plant_config, gains=gains, landing=landing,
            use_position_loop=use_position_loop, period=None,
            acceleration_feedforward=acceleration_feedforward,
            initial_state=initial_state)
        self._ref_sys = ref_sys
        K_pos, A, B, C, D, layout = linear_adrc_matrices(
            plant_config=ref_sys.plant_config, gains=ref_sys.gains,
            landing=landing, use_position_loop=use_position_loop,
            acceleration_feedforward=acceleration_feedforward,
            nominal_yaw=nominal_yaw)
        self.layout = layout
        tilt = ref_sys.gains.max_tilt
        b = DiagramBuilder()
        inputs = b.AddNamedSystem("inputs", Multiplexer([12, REFERENCE_SIZE]))
        pos = b.AddNamedSystem("position_loop", MatrixGain(K_pos))
        sat = b.AddNamedSystem("tilt_bound", Saturation(
            np.full(2, -tilt), np.full(2, tilt)))
        law_in = b.AddNamedSystem("law_inputs", Multiplexer(
            [12 + REFERENCE_SIZE, 2]))
        self.law = b.AddNamedSystem("eso_and_law", LinearSystem(A, B, C, D))
        outs = b.AddNamedSystem("outputs", Demultiplexer([4, 12, 6]))
        b.Connect(inputs.get_output_port(), pos.get_input_port())
        b.Connect(pos.get_output_port(), sat.get_input_port())
        b.Connect(inputs.get_output_port(), law_in.get_input_port(0))
        b.Connect(sat.get_output_port(), law_in.get_input_port(1))
        b.Connect(law_in.get_output_port(), self.law.get_input_port())
        b.Connect(self.law.get_output_port(), outs.get_input_port())
        b.ExportInput(inputs.get_input_port(0), "state")
        b.ExportInput(inputs.get_input_port(1), "reference")
        b.ExportOutput(outs.get_output_port(0), "U_command")
        b.ExportOutput(outs.get_output_port(1), "estimated_state")
        b.ExportOutput(outs.get_output_port(2), "total_disturbance")
        b.ExportOutput(sat.get_output_port(), "attitude_setpoint")
        b.BuildInto(self)

    def SetInitialEstimate(self, root_context, state,
                           total_disturbance=None) -> None:
        """ESO estimates ``state`` (12) and ``total_disturbance`` (4)."""
        self.law.GetMyMutableContextFromRoot(root_context) \
            .SetContinuousState(self._ref_sys.initial_eso_state(
                np.asarray(state, float), total_disturbance))
