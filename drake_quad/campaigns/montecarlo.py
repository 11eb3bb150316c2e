"""Seeded Monte Carlo robustness campaigns (``drake-quad montecarlo``).

A campaign file (``drake_quad/scenarios/mc_<name>.yaml``) is a
:class:`~drake_quad.campaigns.mc_schema.MonteCarloConfig`: a base scenario in
the sections of ``drake-quad mission`` and the ranges each sample draws
from. Sample ``i`` has the seed ``sample_seed(config.seed, i)``; everything
random about it is drawn from that seed alone (:mod:`~drake_quad.campaigns.sampling`), so ``--replay
SEED`` re-runs exactly the same sample, and every mission row's draw is data
of a complete mission scenario (``failed/*.yaml`` replays with ``drake-quad
mission FILE``).

The campaign composes existing closed loops, never rewires one
(:mod:`~drake_quad.campaigns.kinds`):

- ``landing``: the retrieval landing of Section 5.2.2 after the visual
  refinement, the one landing loop of :mod:`~drake_quad.campaigns.
  landing_loop` (Plant B without the capsule, true mass/inertia perturbed,
  the controller keeps the nominal model, the one RotorMixer with the
  sample's rotor limit, landing ADRC fed by noisy measurements, wind = Eq
  3.26 sinusoid + Dryden turbulence);
- ``mission``: the whole deploy-and-retrieve mission, ``simulate_mission``
  of the sample's MissionScenario (survey point, stored-position error,
  noise seed, IMU bias, and in ``mission.faults`` the mass/inertia factors,
  rotor limits and Dryden turbulence);
- ``faults``: the deterministic fault scenarios of
  :data:`~drake_quad.campaigns.fault_catalog.FAULTS` (mission-scenario
  overlays, timed faults keyed to supervisor modes), each with the safe mode
  it must end in.

Every finished sample is appended to the output folder's sample journal
(:mod:`~drake_quad.campaigns.journal`, flown by
:mod:`~drake_quad.campaigns.campaign`: resumable, stopped in order by
SIGINT/SIGTERM); the outputs are built from the journal
(:mod:`~drake_quad.campaigns.report`): ``samples.csv``,
``summary.json``/``summary.md`` with Clopper-Pearson intervals, histograms
and the landing scatter.

This module is the campaigns' public face: it re-exports the pieces.
"""

from __future__ import annotations

from drake_quad.campaigns.fault_catalog import FAULTS, Fault
from drake_quad.campaigns.kinds import (
    mission_row, run_fault, run_landing_sample, run_mission_sample,
    run_sample, sample_task, touchdown_speeds)
from drake_quad.campaigns.mc_schema import (
    KINDS, ZONE_OF_REACH, MonteCarloConfig, config_to_dict, load_montecarlo,
    montecarlo_from_dict, validate_montecarlo)
from drake_quad.campaigns.report import (
    CSV_COLUMNS, plot_campaign, summarize, summary_markdown,
    write_failed_scenarios, write_rows_csv)
from drake_quad.campaigns.sampling import (
    campaign_payloads, draw_sample, fault_names, fault_scenario, imu_bias,
    landing_loop_for, mission_scenario_for, perturbed_parameters,
    sample_sections, sample_seed)

__all__ = [
    "CSV_COLUMNS", "FAULTS", "Fault", "KINDS", "MonteCarloConfig",
    "ZONE_OF_REACH", "campaign_payloads", "config_to_dict",
    "draw_sample", "fault_names", "fault_scenario", "imu_bias",
    "landing_loop_for", "load_montecarlo", "mission_row",
    "mission_scenario_for", "montecarlo_from_dict", "perturbed_parameters",
    "plot_campaign", "run_fault", "run_landing_sample", "run_mission_sample",
    "run_sample", "sample_sections", "sample_seed", "sample_task",
    "summarize",
    "summary_markdown", "touchdown_speeds", "validate_montecarlo",
    "write_failed_scenarios", "write_rows_csv"]
