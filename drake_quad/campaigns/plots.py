"""Figures of the campaigns (matplotlib, Agg)."""

from __future__ import annotations

import numpy as np


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_convergence(result, path) -> None:
    plt = _plt()
    it = [h["iteration"] for h in result.history]
    fig, ax = plt.subplots(2, 1, figsize=(6, 5), sharex=True)
    ax[0].semilogy(it, [max(h["objective"], 1e-12) for h in result.history],
                   "o-")
    ax[0].set_ylabel("objective (normalised ISE)")
    ax[1].plot(it, [h["worst_margin"] for h in result.history], "o-")
    ax[1].axhline(0.0, color="k", lw=0.8)
    ax[1].set_ylabel("worst bound margin [-]")
    ax[1].set_xlabel("SQP iteration")
    ax[0].set_title("SLSQP convergence")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_responses(problem, result, path, *, labels=("y", "u")) -> None:
    """Before/after (and table) step responses with the bounds drawn."""
    from drake_quad.campaigns.tuning import bound_values
    plt = _plt()
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    t = np.linspace(0.0, problem.duration, 400)
    h = problem.final - problem.initial
    upper, lower = problem.step.bounds(problem.duration)
    for segs, side in ((upper, "upper"), (lower, "lower")):
        b = problem.initial + h * bound_values(segs, t)
        ax[0].fill_between(t, b, b + (0.3 * h if side == "upper" else -0.3 * h),
                           color="tab:red", alpha=0.15, step="post",
                           label="bound" if side == "upper" else None)
        ax[0].plot(t, b, color="tab:red", lw=0.8)
    for segs, side in ((problem.effort.upper, 1), (problem.effort.lower, -1)):
        if segs:
            b = bound_values(segs, t)
            span = np.nanmax(np.abs(b)) * 0.2 + 1.0
            ax[1].fill_between(t, b, b + side * span, color="tab:red",
                               alpha=0.15)
            ax[1].plot(t, b, color="tab:red", lw=0.8)
    for r, name, style in ((result.initial_response, "initial", "--"),
                           (result.final_response, "tuned", "-"),
                           (result.table_response, "thesis table", ":")):
        if r is None or r.get("failure"):
            continue
        ax[0].plot(r["t"], r["y"], style, label=name)
        ax[1].plot(r["t"], r["u"], style, label=name)
    ax[0].set_ylabel(labels[0])
    ax[1].set_ylabel(labels[1])
    ax[1].set_xlabel("t [s]")
    ax[0].legend(loc="lower right", fontsize=8)
    ax[0].set_title(f"{problem.problem}: step response and requirements")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
