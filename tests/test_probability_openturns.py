"""Subset simulation against OpenTURNS' (an implementation chutesim did not write) and a
brute-force Monte Carlo on limit states without a closed form
(tests/validation/openturns_subset.py): 50 seeded runs of each, their means within three
combined standard errors of each other and of the brute force's 10^7 samples. openturns is in
the `test` extra, so a missing one fails the import here instead of skipping. The report's §7
prints the same comparison."""

from __future__ import annotations

import openturns  # noqa: F401
import pytest
from validation.openturns_subset import CASES, Case, compare


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_subset_simulation_agrees_with_openturns_and_brute_force(case: Case) -> None:
    r = compare(case)
    truth = (r.truth, r.truth_se)
    assert r.z(r.ours_mean_se, truth) <= 3.0
    assert r.z(r.theirs_mean_se, truth) <= 3.0
    assert r.z(r.ours_mean_se, r.theirs_mean_se) <= 3.0
    # The two spend alike (1000 samples a level, conditional probability 0.1), so the
    # agreement is not bought with many more evaluations on one side.
    assert 0.5 <= r.ours_flights / r.theirs_evals <= 1.5
    # The comparison can fail: a 20 % bias is beyond three standard errors of the truth.
    biased = (1.20 * r.ours_mean_se[0], r.ours_mean_se[1])
    assert r.z(biased, truth) > 3.0
