"""Why the Section 6.4.3 landing (adrc_landing.yaml) hits the ground,
and the landing the thesis describes (Figs 6.50-6.56).

Each variant changes one thing against the scenario as written (profile L1
of Eq 4.85, Table 6.4 gains, b0 = G, sigma_z = 0.14 m) and reports the
touchdown numbers of :func:`landing_numbers`. The causes, measured:

- the ESO starts with F^ = 0 while the true altitude disturbance is -g, so
  Eq 4.67's U1 = (v - F^)/b0 is about zero for the first ~0.3 s: the
  vehicle falls freely before the observer (slowest pole -1.16 +- 3.73j of
  Table 6.4's p1..p4) has caught up;
- profile L1 itself descends at up to alpha beta / (4 (1 + gamma)) =
  6.06 m/s around t = c/beta = 1 s, and Table 6.4's PD (k1 = 1.96,
  k2 = 2.85: poles -1.16, -1.69 rad/s) is slower than that descent;
- the noise is not what makes it crash (sigma_z = 0 crashes the same way),
  nor is b0 = G (Section 4.3.3): G(z) <= 1.02 above 1 m, where the vehicle
  already descends at ~6 m/s.

Started at the hover it starts in (F^ = -g), the same scenario lands softly
(the landing the thesis describes).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_quad.analysis.logging import SimulationLog

# [m] a contact is counted when the skids are within this of their rest
# height (the skid spring compresses ~2 mm under the vehicle's weight).
CONTACT_MARGIN = 0.005


@dataclasses.dataclass(frozen=True)
class LandingNumbers:
    # [m/s] the largest descent speed before the first contact.
    peak_descent_speed: float
    # [s] first time the skids reach the ground (nan: never).
    touchdown_time: float
    # [m/s] descent speed at that time.
    touchdown_speed: float
    # [m] highest skid clearance after the first contact (0: no bounce).
    bounce_height: float
    # [m] rms(z - z_L) over the whole run.
    rms_profile_error: float
    # [-] fraction of the run with a rotor at a limit.
    saturated_fraction: float


def profile_peak_rate(alpha: float, beta: float, gamma: float) -> float:
    """[m/s] max |z_L'| of Eq 4.85: alpha beta E/D^2 peaks at E = 1 + gamma,
    giving alpha beta / (4 (1 + gamma))."""
    return alpha * beta / (4.0 * (1.0 + gamma))


def landing_numbers(log: SimulationLog, skid_height: float) -> LandingNumbers:
    """Touchdown and bounce of a landing log (state z, zdot; reference z)."""
    t = log.t
    z = log.channel("state", "z")
    vz = log.channel("state", "zdot")
    clearance = z - skid_height
    contact = np.flatnonzero(clearance <= CONTACT_MARGIN)
    if contact.size == 0:
        td_t, td_v, bounce, k = math.nan, math.nan, 0.0, len(t)
    else:
        k = int(contact[0])
        # The last sample before contact carries the impact speed.
        j = max(k - 1, 0)
        td_t, td_v = float(t[k]), float(-vz[j])
        bounce = float(max(np.max(clearance[k:]), 0.0))
    peak = float(np.max(-vz[:max(k, 1)]))
    err = z - log.reference_value("z")
    sat = float(np.mean(log["saturated"][:, 0] > 0)) if log.has(
        "saturated") else 0.0
    return LandingNumbers(
        peak_descent_speed=peak, touchdown_time=td_t, touchdown_speed=td_v,
        bounce_height=bounce, rms_profile_error=float(np.sqrt(np.mean(
            err ** 2))), saturated_fraction=sat)


# Variants: (name, what it changes, scenario override text, ESO warm start).
# The warm start is the hover equilibrium's total disturbance F_z = -g.
VARIANTS = (
    ("as_written", "adrc_landing.yaml as written", None, False),
    ("no_noise", "sigma_z = 0", "{noise: {sigma: {z: 0.0}}}", False),
    ("plain_eso_no_G", "Eq 4.66 ESO (Table 6.3), b0 without G, no noise",
     "{controller: {landing_eso: false}, noise: {sigma: {z: 0.0}}}", False),
    ("warm_start", "ESO starts at F^ = -g (the hover it starts in)",
     None, True),
    ("hover_first", "c = 15: a 3 s hover before L1's descent (the ESO "
     "converges while hovering)", "{duration: 8.0, reference: {landing: "
     "{c: 15.0}}}", False),
    ("warm_start_slow", "F^ = -g and beta = 1.25, c = 3.75 (peak descent "
     "1.5 m/s)", "{duration: 10.0, reference: {landing: {beta: 1.25, "
     "c: 3.75}}}", True),
    ("warm_start_slow_no_G", "as warm_start_slow with the Eq 4.66 ESO "
     "(Table 6.3) and b0 without G, no noise (uncompensated)",
     "{duration: 10.0, controller: {landing_eso: false}, noise: {sigma: "
     "{z: 0.0}}, reference: {landing: {beta: 1.25, c: 3.75}}}", True),
)


def run_variant(name: str, *, duration: float | None = None,
                seed: int | None = None):
    """(scenario, log, LandingNumbers) of one VARIANTS entry; ``seed``
    replaces the scenario's ``random_seed`` (the sensor-noise draw)."""
    from drake_quad.analysis.simulation import run_scenario
    from drake_quad.experiments import load_scenario, plant_config
    from drake_quad.scenario.catalog import scenario_file
    by_name = {v[0]: v for v in VARIANTS}
    if name not in by_name:
        raise ValueError(f"landing variant {name!r}: choose one of "
                         f"{sorted(by_name)}")
    _, _, text, warm = by_name[name]
    s = load_scenario(scenario_file("adrc_landing"),
                      scenario_text=text)
    if duration is not None:
        s = dataclasses.replace(s, duration=duration)
    if seed is not None:
        s = dataclasses.replace(s, random_seed=seed)
    cfg = plant_config(s)
    dist = [0.0, 0.0, 0.0, -cfg.quad.gravity] if warm else None
    log = run_scenario(s, initial_disturbance=dist).log
    return s, log, landing_numbers(log, cfg.quad.skid_height)
