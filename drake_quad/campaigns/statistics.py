"""Campaign statistics: exact binomial (Clopper-Pearson) intervals and
distribution summaries."""

from __future__ import annotations

import math

import numpy as np
import scipy.stats

from drake_quad.checks.ranges import check_range, outside


def clopper_pearson(successes: int, trials: int,
                    confidence: float = 0.95) -> tuple[float, float]:
    """Exact two-sided Clopper-Pearson interval for a binomial proportion.

    lower = Beta(alpha/2; k, n - k + 1), upper = Beta(1 - alpha/2; k + 1, n - k),
    with lower = 0 at k = 0 and upper = 1 at k = n.
    """
    for name, v in (("successes", successes), ("trials", trials)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
            raise ValueError(f"clopper_pearson.{name} must be an integer; "
                             f"got {v!r}")
    if trials < 1:
        raise outside("clopper_pearson.trials", trials, 1, math.inf)
    if not 0 <= successes <= trials:
        raise outside("clopper_pearson.successes", successes, 0, int(trials))
    if not isinstance(confidence, float):
        raise ValueError(f"clopper_pearson.confidence must be a float; got "
                         f"{confidence!r}")
    check_range("clopper_pearson.confidence", confidence, 0.0, 1.0,
                lo_open=True, hi_open=True)
    alpha = 1.0 - confidence
    k, n = int(successes), int(trials)
    lo = 0.0 if k == 0 else float(scipy.stats.beta.ppf(alpha / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(scipy.stats.beta.ppf(1 - alpha / 2, k + 1,
                                                      n - k))
    return lo, hi


def rate_summary(successes: int, trials: int,
                 confidence: float = 0.95) -> dict:
    """Success rate with its Clopper-Pearson interval, as a JSON-ready dict."""
    lo, hi = clopper_pearson(successes, trials, confidence)
    return {"successes": int(successes), "trials": int(trials),
            "rate": successes / trials, "ci_low": lo, "ci_high": hi,
            "confidence": confidence}


def distribution_summary(values, percentiles=(50, 95)) -> dict:
    """P50/P95/max/mean of the finite entries of ``values`` (NaN = missing:
    e.g. no landing happened); ``count`` is how many were finite."""
    v = np.asarray([x for x in values if x is not None], dtype=float)
    v = v[np.isfinite(v)]
    out = {"count": int(v.size)}
    if v.size == 0:
        out.update({f"p{p}": math.nan for p in percentiles})
        out.update(max=math.nan, mean=math.nan)
        return out
    for p in percentiles:
        out[f"p{p}"] = float(np.percentile(v, p))
    out["max"] = float(v.max())
    out["mean"] = float(v.mean())
    return out
