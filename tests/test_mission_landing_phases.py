"""The landing error by phase (end of ALIGN, 1 m up, touchdown) read off a
mission's logs, against a hand-made flight whose distances are known."""

import math

import numpy as np

from drake_quad.mission.run import LANDING_PHASES, landing_error_by_phase
from drake_quad.mission.supervisor.modes import Mode


def _logs():
    # 0-2 s ALIGN at 5 m, 3 cm east of the capsule at (1, 2); 2-3 s
    # ATTITUDE_LOCK; 3-8 s DESCEND at 1 m/s from 5 m (drifting north at
    # 1 cm/s, resting on the skids at 0.15 m from 7.85 s); TOUCHDOWN from
    # 8 s.
    t = np.arange(0.0, 8.0, 0.02)
    x = np.zeros((len(t), 12))
    x[:, 8] = 1.03
    x[:, 10] = 2.0 + 0.01 * np.clip(t - 3.0, 0.0, None)
    x[:, 6] = np.clip(5.0 - np.clip(t - 3.0, 0.0, None), 0.15, None)
    mode = np.where(t < 2.0, Mode.ALIGN, np.where(
        t < 3.0, Mode.ATTITUDE_LOCK, np.where(t < 8.0, Mode.DESCEND,
                                              Mode.TOUCHDOWN)))
    return {"logger_state": (t, x),
            "logger_mode": (t, mode.astype(float)[:, None])}


def test_each_phase_reads_the_distance_at_its_instant():
    logs = _logs()
    e = landing_error_by_phase(logs, 7.9, (1.0, 2.0, 0.0))
    assert tuple(e) == LANDING_PHASES
    # End of ALIGN: the last logged sample before 2 s, no drift yet.
    assert math.isclose(e["align_end"], 0.03, abs_tol=1e-9)
    # z = 5 - (t - 3) < 1 first at t = 7.02 s: 4.02 s of drift north.
    assert math.isclose(e["at_1m"], math.hypot(0.03, 0.0402), rel_tol=1e-6)
    assert math.isclose(e["touchdown"], math.hypot(0.03, 0.049), rel_tol=1e-6)
    # A touchdown before the descent got to 1 m has no 1 m phase.
    assert landing_error_by_phase(logs, 6.5, (1.0, 2.0, 0.0))["at_1m"] is None


def test_a_mission_without_alignment_has_no_align_phase():
    logs = _logs()
    t, m = logs["logger_mode"]
    logs["logger_mode"] = (t, np.full_like(m, float(Mode.LAND)))
    e = landing_error_by_phase(logs, 7.9, (1.0, 2.0, 0.0))
    assert e["align_end"] is None and e["at_1m"] is None
    assert e["touchdown"] is not None
