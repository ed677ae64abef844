"""The pooled balance targets: paired differences from the law resample the same held-out seeds
for both, run by run, and the verdicts read the thresholds as the learning issue states them."""

import numpy as np
import pandas as pd
import pytest

from biped_marl.workers.reporting.pooled_targets import PooledTargets, _pooled, paired_differences


def _walks(successes, chatter=0.2, rms=0.04, n=10):
    return pd.DataFrame({"success": [k < successes for k in range(n)],
                         "steps": [100] * n,
                         "chatter_x_share": [chatter] * n, "chatter_y_share": [chatter] * n,
                         "zmp_rms_x_m": [rms] * n, "zmp_rms_y_m": [rms] * n})


def test_identical_walks_differ_by_nothing():
    runs = [_walks(7), _walks(9)]
    diffs = paired_differences(runs, [f.copy() for f in runs], np.random.default_rng(0), 200)
    assert all(d == (0.0, 0.0, 0.0) for d in diffs.values())


def test_a_paired_difference_keeps_its_sign_and_pools_every_step():
    champions = [_walks(9, chatter=0.1, rms=0.03), _walks(8, chatter=0.1, rms=0.03)]
    laws = [_walks(8), _walks(8)]
    diffs = paired_differences(champions, laws, np.random.default_rng(0), 500)
    walks, low, high = diffs["walks"]
    assert walks == pytest.approx(0.05) and low >= 0.0 and high > 0.0
    assert diffs["chatter_x"] == pytest.approx((-0.1, -0.1, -0.1))
    assert diffs["rms_y_m"][0] == pytest.approx(-0.01)
    pooled = _pooled(champions, [np.arange(10), np.arange(10)])
    assert pooled["walks"] == pytest.approx(17 / 20)


def test_the_thresholds_are_the_issues():
    t = PooledTargets()
    assert (t.walks_slack, t.mcnemar_alpha, t.chatter_slack, t.rms_slack_m, t.j50_slack_ns) == \
        (8, 0.05, 0.02, 0.002, 0.5)
