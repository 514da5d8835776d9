"""Typed experiment records: a stored dict read into a record and written back is the
same dict (keys, order, values), so existing workspaces and memory files still read."""

from __future__ import annotations

import json

import pytest

from scoutsim.experiments.batch import averages
from scoutsim.experiments.evaluation import CSV_COLUMNS, rows_csv
from scoutsim.experiments.records import (
    CurveRow,
    GAEntry,
    GAState,
    Measures,
    ResultRow,
    TrainingProgress,
)

RESULT = {
    "controller": "SCOUt-FH",
    "goal": "find-human",
    "template": "EASY",
    "world_index": 3,
    "operation_index": 1,
    "world_seed": 2654435761,
    "seed": 97,
    "goal_completion": 100.0,
    "actions": 42,
    "remaining_health": 87.5,
    "remaining_energy": 61.23456789,
    "end_reason": "goal",
    "rules": "scout-2018",
}

CURVE = {
    "iteration": 2,
    "memory_sars": 66,
    "scout_goal_completion": 25.0,
    "random_goal_completion": 7.03125,
    "difference_goal_completion": 17.96875,
    "scout_actions": 19.625,
    "random_actions": 90.25,
    "difference_actions": -70.625,
    "scout_remaining_health": 37.5,
    "random_remaining_health": 12.5,
    "difference_remaining_health": 25.0,
    "scout_remaining_energy": 76.85564432678258,
    "random_remaining_energy": 50.69618081880177,
    "difference_remaining_energy": 26.15946350798081,
}

ENTRY = {
    "generation": 1,
    "best_fitness": 0.9770270946170594,
    "mean_fitness": 0.8123,
    "evaluated": 8,
    "best_genome": [0.41, 0.2, 10.0],
}


def stored(data):
    """`data` as the workspace gives it back (JSON text and back)."""
    return json.loads(json.dumps(data))


def same(a, b) -> bool:
    """Equal, with the same key order at every level."""
    return json.dumps(a) == json.dumps(b)


def test_a_result_row_round_trips_with_its_keys_in_stored_order():
    row = ResultRow.from_dict(stored(RESULT))
    assert row.controller == "SCOUt-FH" and row.actions == 42 and row.world_seed == 2654435761
    assert same(row.to_dict(), RESULT)
    assert tuple(row.to_dict()) == CSV_COLUMNS


def test_a_row_stored_before_rule_sets_ran_under_the_thesis_rules():
    old = {k: v for k, v in RESULT.items() if k != "rules"}
    assert ResultRow.from_dict(old).rules == "thesis"


def test_a_result_row_needs_every_field():
    with pytest.raises(KeyError):
        ResultRow.from_dict({k: v for k, v in RESULT.items() if k != "end_reason"})


def test_a_curve_row_round_trips_with_the_measures_interleaved():
    row = CurveRow.from_dict(stored(CURVE))
    assert row.scout.goal_completion == 25.0 and row.random.actions == 90.25
    assert same(row.to_dict(), CURVE)


def test_a_curve_row_of_two_means_holds_their_difference():
    scout, random = Measures(50.0, 20.0, 80.0, 60.0), Measures(10.0, 90.0, 40.0, 30.0)
    row = CurveRow.of(1, 12, scout, random)
    assert row.difference == Measures(40.0, -70.0, 40.0, 30.0)
    assert same(CurveRow.from_dict(stored(row.to_dict())).to_dict(), row.to_dict())


@pytest.mark.parametrize("continued", [False, True])
def test_training_progress_round_trips_with_its_settings_as_recorded(continued):
    settings = {"goal": "both", "templates": ["EASY"], "sensors": "elevation,water", "seed": 5, "variation": 2}
    if continued:
        settings["continued_from_existing_memory"] = True
    data = {"settings": settings, "iterations_done": 2, "operations_done": 1, "curves": [CURVE, CURVE]}
    progress = TrainingProgress.from_dict(stored(data))
    assert progress.iterations_done == 2 and len(progress.curves) == 2
    assert same(progress.to_dict(), data)


def test_a_fresh_training_progress_is_stored_as_before():
    assert same(
        TrainingProgress({"goal": "find-human"}).to_dict(),
        {"settings": {"goal": "find-human"}, "iterations_done": 0, "operations_done": 0, "curves": []},
    )


def test_a_ga_entry_and_state_round_trip():
    entry = GAEntry.from_dict(stored(ENTRY))
    assert entry.best_genome == (0.41, 0.2, 10.0)
    assert same(entry.to_dict(), ENTRY)
    state = {
        "generation": 1,
        "population": [[0.1, 0.2, 3.0], [0.4, 0.5, 6.0]],
        "fitness": [0.5, 0.25],
        "history": [{**ENTRY, "generation": 0}, ENTRY],
    }
    record = GAState.from_dict(stored(state))
    assert record.population[1] == (0.4, 0.5, 6.0) and record.history[1] == entry
    assert same(record.to_dict(), state)


def test_tables_and_csv_are_the_same_from_records_and_from_stored_dicts():
    other = {**RESULT, "controller": "Random", "goal_completion": 0.0, "actions": 90, "end_reason": "energy"}
    dicts = [RESULT, other, {**RESULT, "world_index": 4, "actions": 10}]
    records = [ResultRow.from_dict(d) for d in dicts]
    assert rows_csv(records) == rows_csv(dicts)
    assert averages(records) == averages(dicts)
    assert averages(records)[0]["actions"] == 26.0 and averages(records)[0]["operations"] == 2
