"""Durability damage (equation 3.2): one implementation, `Durability.damages`, which
the simulation's damage table applies to the whole layer; thresholds that overlap
(lower above upper) make a value between them pay for both."""

from __future__ import annotations

import numpy as np
import pytest

from scoutsim.agent import AgentSpec
from scoutsim.agent.body import Durability, default_durabilities
from tests.test_body import make_world, sim_on

# lower above upper: 30 and below is beyond the lower threshold only, 50 and above
# beyond the upper only, and between them beyond both
OVERLAPPING = Durability(
    element_type="Temperature",
    damage_upper_threshold=30.0,
    damage_lower_threshold=50.0,
    damage_resistance=0.25,
    damage_per_unit=2.0,
)
TEMPERATURES = [10.0, 30.0, 35.0, 40.0, 49.0, 50.0, 70.0]
BEYOND = [40.0, 20.0, 20.0, 20.0, 20.0, 20.0, 40.0]  # |v − threshold| summed over the thresholds crossed


def health_lost_standing_on(temperature: float, durability: Durability) -> float:
    """Health a scan costs on a cell of `temperature` with only `durability`."""
    world = make_world(3, 3, temperature=temperature)
    sim = sim_on(world, (1, 1), agent=AgentSpec(durabilities=[durability]))
    return -sim.step("scan:decibel").health_change


@pytest.mark.parametrize(("temperature", "beyond"), list(zip(TEMPERATURES, BEYOND)))
def test_the_simulation_charges_both_overlapping_thresholds(temperature, beyond):
    assert health_lost_standing_on(temperature, OVERLAPPING) == pytest.approx(beyond * 0.75 * 2.0)


def test_the_scalar_and_the_table_are_the_same_function():
    values = np.array(TEMPERATURES + [np.nan])
    table = OVERLAPPING.damages(values)
    assert table.tolist()[:-1] == [OVERLAPPING.damage(v) for v in TEMPERATURES]
    assert table[-1] == 0.0 and OVERLAPPING.damage(float("nan")) == 0.0
    assert [health_lost_standing_on(v, OVERLAPPING) for v in TEMPERATURES] == pytest.approx(table[:-1].tolist())


def test_an_overlap_makes_every_cell_a_hazard():
    world = make_world(2, 3, temperature=np.array([[10.0, 30.0, 40.0], [50.0, 70.0, 45.0]]))
    sim = sim_on(world, (0, 0), agent=AgentSpec(durabilities=[OVERLAPPING]))
    assert sim.hazard_cells.all()


def test_the_thesis_thresholds_charge_one_side_at_a_time():
    water, temperature = default_durabilities()
    values = np.array([-80.0, -50.0, 20.0, 150.0, 180.0])
    assert temperature.damages(values).tolist() == pytest.approx([3.0, 0.0, 0.0, 0.0, 3.0])
    assert water.damages(np.array([0.0, 0.25, 0.5])).tolist() == pytest.approx([0.0, 0.0, 50.0])
