"""The verdict rules for the planning/vision reproduce entries (read from
their check strings) and the campaign table's intervals."""

import math

import numpy as np
import pytest

from drake_quad.reproduce import trial
from drake_quad.reproduce.verdicts import judge


@pytest.mark.parametrize("figure, check, verdict", [
    ("Fig 6.60", "kSolutionFound (Success); T = 1.7 s; final-state error "
     "0.00e+00; cost 568", "agree"),
    ("Fig 6.60", "kSolutionFound (Success); T = 1.7 s; final-state error "
     "2.0e-02; cost 568", "disagree"),
    ("Fig 6.61", "u in [0.4556, 30.94] within the mixer bounds [0, 58.8]",
     "agree"),
    ("Fig 6.61", "u in [-1.0, 30.94] within the mixer bounds [0, 58.8]",
     "disagree"),
    ("Fig 5.11", "20/20 views accepted; fx 443.45 px (true 443.41), errors "
     "fx +0.010 %, fy +0.002 %, cx +0.023 %, cy -0.230 %", "partly"),
    ("Fig 5.16", "rendered cap centre pixel RGB = (0, 0, 255); soil", "partly"),
    ("Fig 5.16", "rendered cap centre pixel RGB = (10, 20, 230); soil",
     "agree"),
    ("Fig 5.17", "mean R, G, B over the cap mask = 59, 46, 169", "agree"),
    ("Fig 5.18", "one blob kept; attitude-compensated world error 2.1 mm",
     "agree"),
    ("Fig 5.19", "centroid ...; world error 12.5 mm", "disagree"),
    ("Fig 5.20", "vector (+81.6, -55.1) px -> capsule at (+0.179, +0.121) m, "
     "true (+0.180, +0.120) m", "agree"),
    ("Fig 5.20", "vector (+81.6, -55.1) px -> capsule at (+0.199, +0.121) m, "
     "true (+0.180, +0.120) m", "disagree"),
])
def test_rules_read_the_numbers(figure, check, verdict):
    v, threshold = judge({"figure": figure, "check": check})
    assert v == verdict and threshold.startswith("agree if")


def test_unreadable_check_is_not_judged_and_own_verdicts_win():
    assert judge({"figure": "Fig 6.60", "check": "solved"})[0] == \
        "not judged"
    assert judge({"figure": "Fig 6.2", "check": "x", "verdict": "partly",
                  "threshold": "agree if y"}) == ("partly", "agree if y")


def test_quantile_interval_covers_the_true_p95():
    # Exponential(1): P95 = ln 20. The distribution-free interval must
    # cover it in about 95 % of 400 campaigns of 300 samples.
    rng = np.random.default_rng(7)
    true = math.log(20.0)
    hits = 0
    for _ in range(400):
        lo, hi = trial.quantile_interval(rng.exponential(size=300), 0.95)
        hits += lo <= true <= hi
    assert 0.92 <= hits / 400 <= 0.995


def test_mean_interval_brackets_the_mean():
    x = np.arange(100.0)
    m, lo, hi = trial.mean_interval(x)
    assert m == pytest.approx(49.5) and lo < m < hi
    # Standard error 2.9: the 95 % interval is about +-1.96 SE wide.
    assert (hi - lo) / 2 == pytest.approx(1.96 * np.std(x) / 10, rel=0.15)


def test_trial_table_reads_a_campaign_folder(tmp_path):
    import json
    d = tmp_path / "thesis_landing"
    d.mkdir()
    rate = dict(successes=3, trials=4, rate=0.75, ci_low=0.19, ci_high=0.99)
    (d / "summary.json").write_text(json.dumps(dict(
        samples=4, inside_zone=rate, crashes=dict(rate, successes=1,
                                                  rate=0.25),
        landing_error=dict(count=4, p50=0.05, p95=0.1, max=0.12))))
    (d / "samples.csv").write_text(
        "index,touchdown_speed\n0,0.1\n1,0.2\n2,nan\n3,0.3\n")
    table, rows = trial.trial_table(tmp_path)
    assert "3/4 = 75.0 %" in table and "not run" in table
    assert rows["thesis_landing"]["speeds"] == [0.1, 0.2, 0.3]
    assert rows["thesis_landing"]["speed_max"] == "0.300"
