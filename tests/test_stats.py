"""The interval code: coverage on known distributions, clusters and replicates
resampled as units, paired differences, and the verdict."""

from __future__ import annotations

import numpy as np
import pytest

from scoutsim.stats import Interval, mean_interval, paired_interval, verdict


def test_the_interval_covers_the_true_mean_about_95_percent_of_the_time():
    rng = np.random.default_rng(1)
    covered = 0
    trials = 300
    for trial in range(trials):
        sample = rng.normal(10.0, 3.0, size=60)
        covered += not mean_interval(sample, resamples=400, seed=trial).excludes(10.0)
    assert 0.90 <= covered / trials <= 0.985


def test_world_clusters_widen_the_interval_when_operations_in_a_world_agree():
    rng = np.random.default_rng(2)
    world_effect = np.repeat(rng.normal(0.0, 5.0, size=40), 5)
    values = world_effect + rng.normal(0.0, 1.0, size=200)
    worlds = np.repeat(np.arange(40), 5)
    naive = mean_interval(values)
    clustered = mean_interval(values, worlds)
    assert clustered.half_width > 1.5 * naive.half_width


def test_clustered_coverage_holds_with_a_world_effect():
    rng = np.random.default_rng(3)
    worlds = np.repeat(np.arange(30), 5)
    covered = 0
    for trial in range(200):
        values = np.repeat(rng.normal(0.0, 4.0, size=30), 5) + rng.normal(0.0, 1.0, size=150) + 50.0
        covered += not mean_interval(values, worlds, resamples=400, seed=trial).excludes(50.0)
    assert 0.88 <= covered / 200 <= 0.99


def test_replicates_are_resampled_as_units():
    rng = np.random.default_rng(4)
    replicates = np.repeat(np.arange(5), 100)
    worlds = np.tile(np.repeat(np.arange(20), 5), 5)
    memory_effect = np.repeat(rng.normal(0.0, 10.0, size=5), 100)
    values = memory_effect + rng.normal(0.0, 1.0, size=500)
    within = mean_interval(values, worlds)
    across = mean_interval(values, worlds, replicates)
    assert across.half_width > 3 * within.half_width


def test_a_paired_difference_cancels_what_the_operations_share():
    rng = np.random.default_rng(5)
    shared = rng.normal(0.0, 20.0, size=300)
    a = shared + 2.0 + rng.normal(0.0, 0.5, size=300)
    b = shared + rng.normal(0.0, 0.5, size=300)
    difference = paired_interval(a, b)
    assert difference.low > 1.5 and difference.high < 2.5
    assert verdict(difference) == "higher"
    unpaired_low = mean_interval(a).low - mean_interval(b).high
    assert unpaired_low < 0  # without pairing the same data would be inconclusive
    with pytest.raises(ValueError, match="same operations"):
        paired_interval(a, b[:-1])


def test_the_same_numbers_give_the_same_interval_and_the_mean_is_the_plain_mean():
    values = [0.0, 100.0, 100.0, 0.0, 100.0, 50.0]
    first = mean_interval(values, worlds=[0, 0, 1, 1, 2, 2])
    assert first == mean_interval(values, worlds=[0, 0, 1, 1, 2, 2])
    assert first.mean == pytest.approx(np.mean(values))
    assert first.low <= first.mean <= first.high


def test_verdicts_read_the_interval_of_a_difference():
    assert verdict(Interval(1.0, 0.2, 1.8)) == "higher"
    assert verdict(Interval(-1.0, -1.8, -0.2)) == "lower"
    assert verdict(Interval(0.5, -0.2, 1.2)) == "inconclusive"
