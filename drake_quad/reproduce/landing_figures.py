"""Figs 6.50-6.56 (the landing of Section 6.4.3) drawn the two ways the
claims judge it, side by side and labelled: as written (the ESO from F^ =
0) and as the thesis describes it (the ESO from the hover's F^ = -g), each
on the scenario's own noise draw (seed). Fig 6.51 shows each flight with
and without the ground-effect compensation b0 = G; Fig 6.50 the noise
integral of every draw with its closed-form spread sigma sqrt(h t).
"""

from __future__ import annotations

import dataclasses
import pathlib
import tempfile

import numpy as np

from drake_quad.experiments import figure_file
from drake_quad.reproduce import claims_landing as cl
from drake_quad.reproduce.closed_forms import held_noise_integral_std
from drake_quad.reproduce.figure_catalog import figure_phrase

# figure -> the claim (rule key) it shows.
FIGURE_CLAIM = {"6.50": "landing_integrator_drift",
                "6.51": "landing_bounce_ground_effect",
                "6.52": "landing_tracks_profile",
                "6.53": "landing_stabilizes_noisy",
                "6.54": "landing_noise_not_amplified",
                "6.55": "landing_stabilizes_noisy",
                "6.56": "landing_aggressive_u1"}
VARIANTS = (cl.COLD, cl.WARM)


def _flights(quick):
    s, _ = cl.landing_run(warm=False, quick=quick)
    own = s.seed
    return {v: cl.landing_run(warm=v == cl.WARM, seed=own, quick=quick)
            for v in VARIANTS}


def _side_by_side(paths, out: pathlib.Path) -> None:
    import cv2
    imgs = [cv2.imread(str(p)) for p in paths]
    h = min(i.shape[0] for i in imgs)
    imgs = [cv2.resize(i, (int(i.shape[1] * h / i.shape[0]), h))
            for i in imgs]
    cv2.imwrite(str(out), np.hstack(imgs))


def _two_ways(fig, flights, out: pathlib.Path) -> None:
    from drake_quad.analysis.plots import plot_figure
    with tempfile.TemporaryDirectory() as tmp:
        paths = []
        for k, (variant, (_, log)) in enumerate(flights.items()):
            d = pathlib.Path(tmp) / str(k)
            d.mkdir()
            spec = dataclasses.replace(fig, title=f"{fig.title}\n{variant}")
            paths.append(plot_figure(spec, log, d))
        _side_by_side(paths, out)


def _fig_6_50(fig, quick, out: pathlib.Path) -> None:
    import matplotlib.pyplot as plt
    seeds = cl.QUICK_SEEDS if quick else cl.SEEDS
    logs = [cl.landing_run(warm=True, seed=k, quick=quick)[1] for k in seeds]
    s, own = cl.landing_run(warm=True, quick=quick)
    sigma, hold = s.noise.sigma["z"], s.noise.sampling_interval
    f, ax = plt.subplots(figsize=(6.4, 3.6), dpi=110)
    t = own.t
    dt = float(np.median(np.diff(t)))
    n = cl.noise_of(own)
    ax.plot(t, n, color="0.7", lw=0.5, label=f"noise n_z (seed "
            f"{s.seed})")
    for k, log in enumerate(logs):
        integral = np.concatenate([[0.0], np.cumsum(cl.noise_of(log)[:-1]
                                                    * dt)])
        ax.plot(log.t, integral, lw=0.8, color="C0", alpha=0.5,
                label="integral of n_z, each draw" if k == 0 else None)
    env = np.array([held_noise_integral_std(sigma, hold, ti) for ti in t])
    ax.plot(t, env, "k--", lw=1.0, label="+-sigma sqrt(h t) (closed form)")
    ax.plot(t, -env, "k--", lw=1.0)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("[m], [m s]")
    ax.set_title(f"Fig {fig.number}: {fig.title}\n{len(logs)} noise draws of "
                 f"sigma_z = {sigma} m held {hold} s", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    f.tight_layout()
    f.savefig(out)
    plt.close(f)


def _fig_6_51(fig, quick, out: pathlib.Path) -> None:
    import matplotlib.pyplot as plt
    s, _ = cl.landing_run(warm=False, quick=quick)
    skid = 0.15
    f, axes = plt.subplots(1, 2, figsize=(11, 3.8), dpi=110, sharey=True)
    for ax, variant in zip(axes, VARIANTS):
        warm = variant == cl.WARM
        for comp, style in ((True, "-"), (False, "--")):
            _, log = cl.landing_run(warm=warm, seed=s.seed,
                                    compensated=comp, quick=quick)
            ax.plot(log.t, log.channel("state", "z"), style, lw=1.2,
                    label="b0 = G (Section 4.3.3)" if comp
                    else "b0 without G (uncompensated)")
        ax.plot(log.t, log.reference_value("z"), ":", color="k", lw=1.0,
                label="profile L1 (Eq 4.85)")
        ax.axhline(skid, color="0.5", lw=0.8)
        ax.set_ylim(0.0, 1.0)
        ax.set_xlabel("time [s]")
        ax.set_title(f"{variant}, seed {s.seed}", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_ylabel("altitude z [m] (skids at 0.15 m)")
    f.suptitle(f"Fig {fig.number}: {fig.title} (in ground effect, z < 1 m)",
               fontsize=10)
    f.tight_layout()
    f.savefig(out)
    plt.close(f)


def reproduce(out_dir: pathlib.Path, quick: bool) -> list[dict]:
    out_dir = pathlib.Path(out_dir)
    sub = out_dir / "chapter6" / "adrc_landing"
    sub.mkdir(parents=True, exist_ok=True)
    flights = _flights(quick)
    scenario = flights[cl.COLD][0]
    finite = all(np.all(np.isfinite(log["state"]))
                 for _, log in flights.values())
    claims = {}
    for c in cl.landing_claims(quick):
        claims.setdefault(c.key, []).append(c)
    entries = []
    for fig in scenario.figures:
        path = sub / f"{figure_file(fig)}.png"
        if finite:
            if fig.number == "6.50":
                _fig_6_50(fig, quick, path)
            elif fig.number == "6.51":
                _fig_6_51(fig, quick, path)
            else:
                _two_ways(fig, flights, path)
        for c in claims[FIGURE_CLAIM[fig.number]]:
            entries.append(dict(
                c.entry(), figure=f"Fig {fig.number}",
                file=str(path.relative_to(out_dir)) if finite else "",
                scenario="adrc_landing", phrase=figure_phrase(fig.number)))
    return entries


__all__ = ["FIGURE_CLAIM", "reproduce"]
