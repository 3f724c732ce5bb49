from __future__ import annotations

import numpy as np
import pytest

from sb3_latent_bonus.experiments.aggregate import iqm, probability_of_improvement, stratified_bootstrap_ci

# A fixed small table: 4 seeds x 3 tasks.
OURS = np.array([[0.9, 0.2, 0.5], [0.8, 0.0, 0.6], [1.0, 0.1, 0.4], [0.7, 0.3, 0.5]])
BASE = np.array([[0.5, 0.2, 0.1], [0.6, 0.0, 0.0], [0.4, 0.4, 0.2], [0.5, 0.1, 0.0]])


def test_iqm_by_hand() -> None:
    # 12 scores sorted: 0.0 0.1 0.2 0.3 0.4 0.5 0.5 0.6 0.7 0.8 0.9 1.0; cut 3 each end.
    assert iqm(OURS) == pytest.approx((0.3 + 0.4 + 0.5 + 0.5 + 0.6 + 0.7) / 6)
    assert iqm(np.array([5.0])) == 5.0
    with pytest.raises(ValueError, match="empty"):
        iqm(np.array([]))


def test_probability_of_improvement_by_hand() -> None:
    # task 0: ours {0.9, 0.8, 1.0, 0.7} beat base {0.5, 0.6, 0.4, 0.5} in all 16 pairs: 1.0
    # task 1: ours {0.2, 0.0, 0.1, 0.3} vs base {0.2, 0.0, 0.4, 0.1}: 0.2 wins 2 ties 1; 0.0 ties 1;
    #         0.1 wins 1 ties 1; 0.3 wins 3 -> (6 + 3 / 2) / 16 = 0.46875
    # task 2: ours {0.5, 0.6, 0.4, 0.5} beat base {0.1, 0.0, 0.2, 0.0} in all pairs: 1.0
    expected = (1.0 + 0.46875 + 1.0) / 3
    assert probability_of_improvement(OURS, BASE) == pytest.approx(expected)
    assert probability_of_improvement(OURS, OURS) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="same tasks"):
        probability_of_improvement(OURS, BASE[:, :2])


def test_stratified_bootstrap_resamples_within_tasks() -> None:
    point, low, high = stratified_bootstrap_ci(OURS, n_resamples=500, seed=0)
    assert point == iqm(OURS)
    assert low <= point <= high
    # Constant within each task: every resample is the same table.
    const = np.array([[0.1, 0.5, 0.9]] * 4)
    assert stratified_bootstrap_ci(const, n_resamples=50) == pytest.approx((0.5, 0.5, 0.5))
    # Same seed, same interval.
    assert stratified_bootstrap_ci(OURS, n_resamples=200, seed=3) == stratified_bootstrap_ci(
        OURS, n_resamples=200, seed=3
    )
    with pytest.raises(ValueError, match="n_runs, n_tasks"):
        stratified_bootstrap_ci(np.zeros(3))


def test_matches_rliable_where_it_is_installed() -> None:
    metrics = pytest.importorskip("rliable.metrics")
    assert iqm(OURS) == pytest.approx(float(metrics.aggregate_iqm(OURS)))
    assert probability_of_improvement(OURS, BASE) == pytest.approx(
        float(metrics.probability_of_improvement(OURS, BASE))
    )
