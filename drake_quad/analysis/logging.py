"""The log of one closed-loop run: read from the diagram's VectorLogSinks,
saved as npz (all signals) and CSV (one column per scalar signal).

Signal names are the logger names without ``logger_`` (``state``,
``estimated_state``, ``total_disturbance``, ``true_disturbance``, ``U``,
``U_command``, ``rotor_speeds``, ``saturated``, ``reference``, ...); each is
an array of shape (N, k) sampled at the common times ``t`` (N).
"""

from __future__ import annotations

import csv
import pathlib
from dataclasses import dataclass, field

import numpy as np

from drake_quad.plants.quadrotor import STATE_NAMES

CHANNELS = ("phi", "theta", "psi", "z", "x", "y")
_COLUMN_NAMES = {
    "state": STATE_NAMES,
    "measured_state": STATE_NAMES,
    "estimated_state": STATE_NAMES,
    "reference": tuple(f"{c}{d}" for c in CHANNELS
                       for d in ("", "_rate", "_acc")),
    "U": ("U1", "U2", "U3", "U4"),
    "U_command": ("U1", "U2", "U3", "U4"),
    "rotor_speeds": ("W1", "W2", "W3", "W4"),
    "saturated": ("saturated",),
    "total_disturbance": CHANNELS,
    "true_disturbance": CHANNELS,
    "ground_effect": ("G",),
    "payload": ("attached",),
    "attitude_setpoint": ("phi_r", "theta_r"),
    "arm_state": ("q", "qdot"),
    "arm_U": ("U_tau",),
}


@dataclass
class SimulationLog:
    """Sampled signals of one run."""
    # [s] sample times (N).
    t: np.ndarray
    # name -> (N, k) array.
    signals: dict[str, np.ndarray] = field(default_factory=dict)
    # Free-form facts about the run (scenario name, wall time, ...).
    meta: dict = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    def has(self, name: str) -> bool:
        return name in self.signals

    def channel(self, signal: str, channel: str) -> np.ndarray:
        """One column by its name, e.g. ``channel("state", "z")``."""
        names = _COLUMN_NAMES.get(signal)
        if names is None or channel not in names:
            raise ValueError(f"signal {signal!r} has no column {channel!r}; "
                             f"columns: {names}")
        return self.signals[signal][:, names.index(channel)]

    def reference_value(self, channel: str) -> np.ndarray:
        """The set-point a channel tracks: the position loop's roll/pitch
        set-points (Eq 4.44) when logged, else the reference input."""
        if channel in ("phi", "theta") and self.has("attitude_setpoint"):
            return self.signals["attitude_setpoint"][
                :, ("phi", "theta").index(channel)]
        return self.signals["reference"][:, 3 * CHANNELS.index(channel)]

    def save_npz(self, path: pathlib.Path) -> None:
        np.savez_compressed(path, t=self.t, **self.signals)

    @staticmethod
    def load_npz(path: pathlib.Path) -> "SimulationLog":
        with np.load(path) as data:
            signals = {k: data[k] for k in data.files if k != "t"}
            return SimulationLog(t=data["t"], signals=signals)

    def columns(self) -> list[str]:
        cols = ["t"]
        for name, arr in self.signals.items():
            names = _COLUMN_NAMES.get(name, tuple(
                str(i) for i in range(arr.shape[1])))
            cols += [f"{name}.{c}" for c in names]
        return cols

    def save_csv(self, path: pathlib.Path) -> None:
        data = np.column_stack([self.t] + list(self.signals.values()))
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(self.columns())
            for row in data:
                w.writerow([f"{v:.9g}" for v in row])


def log_from_diagram(diagram, context) -> SimulationLog:
    """Reads every ``logger_*`` VectorLogSink of ``diagram``."""
    sinks = [s for s in diagram.GetSystems()
             if s.get_name().startswith("logger_")]
    if not sinks:
        raise ValueError("log_from_diagram: the diagram has no logger_*")
    logs = {s.get_name()[len("logger_"):]: s.FindLog(context) for s in sinks}
    t = logs["state"].sample_times() if "state" in logs \
        else next(iter(logs.values())).sample_times()
    signals = {}
    for name, lg in logs.items():
        times, data = lg.sample_times(), lg.data().T
        if times.shape != t.shape or not np.allclose(times, t):
            data = np.column_stack([np.interp(t, times, data[:, j])
                                    for j in range(data.shape[1])])
        signals[name] = np.array(data)
    return SimulationLog(t=np.array(t), signals=signals)
