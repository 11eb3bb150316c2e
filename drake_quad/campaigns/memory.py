"""How much memory a campaign's batch holds, checked before it starts.

A worker flying a batch of ``k`` samples peaks at about ``BASE_MB + k *
per-sample`` MB of resident memory (:func:`batch_memory_mb`), the
per-sample figure by kind and, for missions, by survey field: each
mission keeps its own camera scene, and on the realistic field its own
RenderEngineVtk (its own sun and shadows), which holds its own copy of
every ground texture (:func:`realistic_texture_mb`). The figures are
peak resident set sizes (VmHWM) of a fresh process flying one batch
(docs/decisions.md: "Batch memory"). A mission also leaves memory
behind in its process when it ends (about 9 MB on the flat field, 45 MB
on the realistic one, per mission flown), so a mission campaign gives
every task a fresh worker (``CampaignPool(tasks_per_worker=1)``) and a
worker holds one batch at a time.

:func:`fit_batch_size` compares the estimate with each worker's share of
the memory available now (``MemAvailable`` of ``/proc/meminfo`` over the
worker count, with a margin) and gives the largest batch size that fits,
so a batch is split before it starts rather than killed by the operating
system; when not even one sample per worker fits, the campaign is refused
with the estimate. (With a Dask scheduler the workers are taken to share
this machine's memory; a remote cluster's workers are bounded by their own
``--memory-limit``.)
"""

from __future__ import annotations

import pathlib

from drake_quad.campaigns.mc_schema import MonteCarloConfig

#: [MB] a worker with pydrake loaded and a batch's diagram built, less
#: its samples (measured alone: 229 MB landing, 330 MB flat and 350 MB
#: realistic field missions; one flat mission peaked 360 MB alone and 439 MB
#: while the test suite ran beside it, so the estimate keeps the higher).
BASE_MB = 450.0
#: [MB] peak resident memory each sample of a batch adds (measured 0.39
#: per landing, 29 per flat field mission; a realistic field mission 80
#: plus its ground textures, :func:`realistic_texture_mb`).
PER_SAMPLE_MB = {
    "landing": 0.4,            # the landing loop: states and logs only
    "mission_flat": 30.0,      # the thesis's plain scene
    # the realistic field less its ground textures: its render engine (the
    # colour pipeline and the sun's shadow passes, about 45 MB once
    # rendered), the clutter's geometry in the engine (about 0.5 MB a
    # geometry) and the mission's systems and logs
    "mission_realistic": 80.0,
}
#: Distinct ground textures of a mission's realistic field: one per corner
#: pattern with the blended ground (measured 34 on the short missions'
#: field, 8 m margin), one per kind without.
FIELD_TEXTURES = {True: 34, False: 3}
#: [B] resident bytes per texel of a ground texture in a render engine:
#: RGB from the PNG reader and again from its cast (3 + 3, kept by VTK's
#: pipeline) and the RGBA copy the GL driver keeps once it is drawn (4).
TEXEL_BYTES = 10.4
#: Share of the available memory a campaign's workers may plan to use.
MEMORY_MARGIN = 0.85


def realistic_texture_mb(field) -> float:
    """[MB] the ground textures one sample's render engine holds on the
    realistic ``field`` (vision.field.FieldConfig): FIELD_TEXTURES x
    texture_px^2 x TEXEL_BYTES (e.g. 354 MB at 1024 px, 22 MB at 256 px)."""
    return (FIELD_TEXTURES[bool(field.ground_blend)] * field.texture_px**2
            * TEXEL_BYTES / 2**20)


def per_sample_mb(config: MonteCarloConfig) -> float:
    """[MB] what one more sample of a batch holds."""
    if config.kind == "landing":
        return PER_SAMPLE_MB["landing"]
    field = config.scenario.field
    if not field.realistic:
        return PER_SAMPLE_MB["mission_flat"]
    return PER_SAMPLE_MB["mission_realistic"] + realistic_texture_mb(field)


def batch_memory_mb(config: MonteCarloConfig, size: int) -> float:
    """[MB] estimated peak resident memory of a worker flying ``size``
    samples of ``config`` in one batch."""
    return BASE_MB + size * per_sample_mb(config)


def memory_available_mb(meminfo="/proc/meminfo") -> float | None:
    """[MB] ``MemAvailable`` of ``/proc/meminfo`` (None if unreadable)."""
    try:
        for line in pathlib.Path(meminfo).read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return float(line.split()[1]) / 1024.0
    except (OSError, ValueError, IndexError):
        return None
    return None


def fit_batch_size(config: MonteCarloConfig, size: int, *, workers: int,
                   available: float | None, log=None) -> int:
    """The largest batch size <= ``size`` whose estimate fits one worker's
    share of ``available`` MB (``workers`` at once; 0: this process);
    ``size`` when ``available`` is unknown. Raises ValueError with the
    estimate when one sample per worker does not fit."""
    if available is None:
        return size
    share = MEMORY_MARGIN * available / max(workers, 1)
    per = per_sample_mb(config)
    fit = int((share - BASE_MB) // per) if per > 0 else size
    if fit < 1:
        raise ValueError(
            f"workers = {workers}: one {config.kind} sample per worker "
            f"needs about {batch_memory_mb(config, 1):.0f} MB, and "
            f"{100 * MEMORY_MARGIN:.0f} % of the {available:.0f} MB available "
            f"leaves {share:.0f} MB per worker; use fewer workers")
    if fit >= size:
        return size
    if log is not None:
        log(f"[montecarlo] batch_size {size} would need about "
            f"{batch_memory_mb(config, size):.0f} MB per worker "
            f"({per:.0f} MB per sample), more than the {share:.0f} MB each "
            f"of {max(workers, 1)} worker(s) has ({available:.0f} MB "
            f"available): batches of {fit} (about "
            f"{batch_memory_mb(config, fit):.0f} MB)")
    return fit


__all__ = ["BASE_MB", "FIELD_TEXTURES", "MEMORY_MARGIN", "PER_SAMPLE_MB",
           "TEXEL_BYTES", "batch_memory_mb", "fit_batch_size",
           "memory_available_mb", "per_sample_mb", "realistic_texture_mb"]
