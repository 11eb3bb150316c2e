"""`drake-quad bench` rows of the control sub-package (issue 3, section 5).

The 20 s Plant B + ADRC + wind + noise closed loop (Table 6.3 gains, the
altitude on the noise-modified ESO of Table 6.4, wind alpha = 0.1, beta =
0.25, n = 2, sigma_z = 0.14 m, ADRC discrete at 1 kHz) in its Python and
its C++ (SymbolicVectorSystem) version, beside Drake's C++
``pydrake.examples.QuadrotorPlant`` + ``StabilizingLQRController``, all with
the same integrator: fixed-step RK3 at 1 ms.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from drake_quad.control.fast import (
    MakeAdrcClosedLoop, set_closed_loop_state, simulate_fixed_step)
from drake_quad.control.gains import LandingAdrcGains
from drake_quad.plants import PlantConfig, hover_state

STEP = 0.001
SCHEME = "runge_kutta3"


def _rtf(diagram, context, duration) -> float:
    t0 = time.perf_counter()
    simulate_fixed_step(diagram, context, duration, step=STEP, scheme=SCHEME)
    return duration / (time.perf_counter() - t0)


def lqr_rtf(duration: float) -> float:
    """Drake's C++ quadrotor + LQR, same integrator."""
    from pydrake.examples import QuadrotorPlant, StabilizingLQRController
    b = DiagramBuilder()
    quad = b.AddSystem(QuadrotorPlant())
    lqr = b.AddSystem(StabilizingLQRController(quad, [0.0, 0.0, 1.0]))
    b.Connect(quad.get_output_port(0), lqr.get_input_port())
    b.Connect(lqr.get_output_port(), quad.get_input_port(0))
    d = b.Build()
    ctx = d.CreateDefaultContext()
    ctx.SetContinuousState(np.r_[0.5, -0.5, 1.5, np.zeros(9)])
    return _rtf(d, ctx, duration)


def adrc_rtf(duration: float, *, fast: bool, period=0.001) -> float:
    d = MakeAdrcClosedLoop(plant_config=PlantConfig(model="B"), fast=fast,
                           landing=LandingAdrcGains(), period=period)
    ctx = d.CreateDefaultContext()
    set_closed_loop_state(d, ctx, hover_state(5.0), seed=1)
    return _rtf(d, ctx, duration)


def bench_rows(quick: bool) -> list[dict]:
    T = 2.0 if quick else 20.0
    note = (f"{T:g} s simulated, fixed-step RK3 at 1 ms; Plant B + ADRC "
            "(Table 6.3, altitude ESO Eq 4.76/Table 6.4) + wind + noise")
    lqr = lqr_rtf(T)
    py = adrc_rtf(T, fast=False)
    cxx = adrc_rtf(T, fast=True)
    cxx_cont = adrc_rtf(T, fast=True, period=None)
    best = max(py, cxx, cxx_cont)
    return [
        {"name": "C++ QuadrotorPlant + StabilizingLQRController RTF",
         "value": lqr, "unit": "x real time", "target": None,
         "note": f"{T:g} s, fixed-step RK3 at 1 ms (reference loop)"},
        {"name": "ADRC closed loop RTF, Python plant + Python ADRC (1 kHz)",
         "value": py, "unit": "x real time", "target": ">= 100", "note": note},
        {"name": "ADRC closed loop RTF, SymbolicVectorSystem plant + ADRC "
                 "(1 kHz ZOH)",
         "value": cxx, "unit": "x real time", "target": ">= 100",
         "note": note},
        {"name": "ADRC closed loop RTF, SymbolicVectorSystem, continuous ADRC",
         "value": cxx_cont, "unit": "x real time", "target": ">= 100",
         "note": note},
        {"name": "ADRC closed loop RTF / C++ LQR RTF (best version)",
         "value": best / lqr, "unit": "ratio", "target": ">= 0.35",
         "note": "not reached: see docs/control_derivation.md, 'Speed'"},
    ]


if __name__ == "__main__":
    import sys
    for row in bench_rows(quick="--quick" in sys.argv):
        print(f"{row['name']}: {row['value']:.3g} {row['unit']}")
