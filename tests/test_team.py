"""Team operations (scoutsim.sim.team, docs/teams.md): a team of one is the
single-agent operation bit for bit; agents never share a cell; an agent that is out
stays and stops; knowledge moves only by the communication model; the team's goals;
and no decision depends on a cell no agent knew."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from scoutsim.agent import default_agent
from scoutsim.controllers import make_controller
from scoutsim.errors import Invalid
from scoutsim.rules import Rules
from scoutsim.sim import Simulation, get_goal, run_operation
from scoutsim.sim.team import Communication, TeamSimulation, agent_seed, run_team_operation
from scoutsim.world import build_world, load_builtin_template
from scoutsim.world.world import World
from tests.legacy_state import LegacySimulation

AGENT = default_agent()


def world(template: str = "HARD", seed: int = 7, rules: Rules | None = None) -> World:
    return build_world(load_builtin_template(template), seed, rules)


def controller_for(goal: str, name: str):
    if name == "heuristic":
        return make_controller("heuristic-fh" if goal == "find-human" else "heuristic")
    return make_controller(name)


@pytest.mark.parametrize("rules", ["thesis", "scout-2018"])
@pytest.mark.parametrize("goal", ["find-human", "map-water", "coverage"])
def test_a_team_of_one_is_the_single_agent_operation_bit_for_bit(rules, goal):
    rule_set = Rules.coerce(rules)
    compared = 0
    for template in ("EASY", "MEDIUM", "HARD"):
        for seed in range(6):
            w = world(template, seed, rule_set)
            for name in ("random", "heuristic"):
                single = run_operation(
                    Simulation(w, AGENT, get_goal(goal), seed=seed, rules=rule_set, max_actions=60),
                    controller_for(goal, name),
                )
                team = TeamSimulation(w, [AGENT], get_goal(goal), seed=seed, rules=rule_set, max_actions=60)
                result = run_team_operation(team, [controller_for(goal, name)])
                assert [e.to_dict() for e in result.events[0]] == [e.to_dict() for e in single.events]
                assert result.end.agents[0].to_dict() == single.end.to_dict()
                assert result.summary["goal_completion"] == single.summary["goal_completion"]
                assert result.end.reason == single.end.reason
                compared += 1
    assert compared == 36


def positions_by_step(result) -> list[dict[int, tuple[int, int]]]:
    """Where each agent stood after each step (an out agent where it stopped)."""
    steps = result.end.steps
    where: list[dict[int, tuple[int, int]]] = [{} for _ in range(steps)]
    for k, events in enumerate(result.events):
        last = tuple(result.agents[k]["start"])
        for t in range(steps):
            if t < len(events):
                last = (events[t].row, events[t].col)
            where[t][k] = last
    return where


def test_no_two_agents_ever_share_a_cell_and_blocked_moves_fail_at_the_move_cost():
    blocked_seen = 0
    for seed in range(12):
        w = world("EASY", seed)
        team = TeamSimulation(w, [AGENT] * 8, get_goal("map-water"), seed=seed, max_actions=80)
        result = run_team_operation(team, [make_controller("random") for _ in range(8)])
        starts = [tuple(a["start"]) for a in result.agents]
        assert len(set(starts)) == 8
        for cells in positions_by_step(result):
            assert len(set(cells.values())) == 8, cells
        # a failed move that was not too steep was a blocked one: it cost energy and did not move
        for events in result.events:
            for before, event in itertools.pairwise(events):
                if event.action.startswith("scan") or event.success:
                    continue
                assert (event.row, event.col) == (before.row, before.col)
                assert event.energy_change < 0
                blocked_seen += 1
    assert blocked_seen > 0


def test_a_move_into_a_teammates_cell_fails_for_the_later_agent_in_the_order():
    w = world("EASY", 3)
    cells = [(r, c) for r in range(1, w.height - 1) for c in range(1, w.width - 1)]
    # two agents beside one free cell: agent 0 west of it, agent 1 east of it
    for r, c in cells:
        if (r, c - 1) in cells and (r, c + 1) in cells:
            break
    team = TeamSimulation(w, [AGENT, AGENT], get_goal("map-water"), seed=1, starts=[(r, c - 1), (r, c + 1)])
    team.reset()
    first = team.order()[0]
    events = team.step(["east" if k == 0 else "west" for k in range(2)])
    mover, stopped = first, 1 - first
    assert team.sims[mover].row_col == (r, c)
    blocked = events[stopped]
    assert blocked is not None and not blocked.success
    assert team.sims[stopped].row_col == ((r, c - 1) if stopped == 0 else (r, c + 1))
    assert blocked.energy_change < 0
    assert team.order()[0] == 1 - first  # the order rotates each step


def test_an_agent_that_is_out_stays_on_its_cell_and_acts_no_more():
    seen = 0
    for seed in range(20):
        w = world("HARD", seed)
        team = TeamSimulation(w, [AGENT] * 4, get_goal("map-water"), seed=seed)
        result = run_team_operation(team, [make_controller("random") for _ in range(4)])
        for k, events in enumerate(result.events):
            if result.end.agents[k].reason in ("health", "energy") and len(events) < result.end.steps:
                seen += 1
                stop = (events[-1].row, events[-1].col)
                assert result.agents[k]["position"] == list(stop)
                for cells in positions_by_step(result)[len(events) :]:
                    assert cells[k] == stop
    assert seen > 0
    assert result.end.reason in ("goal", "out")


def test_the_team_ends_when_every_agent_is_out_or_at_the_step_cap():
    w = world("HARD", 2)
    team = TeamSimulation(w, [AGENT] * 3, get_goal("map-water"), seed=2, max_actions=5)
    result = run_team_operation(team, [make_controller("random") for _ in range(3)])
    assert result.end.steps == 5 and result.end.reason in ("action-cap", "goal")
    assert all(len(events) <= 5 for events in result.events)


def known_union(result, team: TeamSimulation, element: str) -> np.ndarray:
    mask = np.zeros(team.cells, dtype=bool)
    for sim in team.sims:
        mask |= sim.known_mask()[sim.element_types.index(element)].ravel()
    return mask


@pytest.mark.parametrize("communication", ["none", "full", "range:3"])
def test_map_water_counts_the_teams_scanned_water_and_credits_each_agent(communication):
    for seed in range(6):
        w = world("HARD", seed)
        team = TeamSimulation(w, [AGENT] * 4, get_goal("map-water"), seed=seed, communication=communication)
        result = run_team_operation(team, [make_controller("heuristic") for _ in range(4)])
        union = known_union(result, team, "Water Depth")
        assert result.end.goal_completion == pytest.approx(union.sum() / team.cells)
        assert sum(a["mapped_cells"].get("Water Depth", 0) for a in result.agents) == union.sum()
        explored = np.zeros(team.cells, dtype=bool)
        for sim in team.sims:
            explored |= sim.known_mask().any(axis=0).ravel()
        assert result.coverage == pytest.approx(explored.mean())


def own_scans(sim: Simulation) -> np.ndarray:
    """The cells the agent's own scans covered (its sensor discs where it scanned)."""
    known = np.zeros((len(sim.element_types), sim.cells), dtype=bool)
    for event in sim.events:
        if event.action.startswith("scan:"):
            e = sim.sensor_names.index(event.action[5:])
            known[e, sim.geometry.disc_indices(event.row * sim.world.width + event.col, e)] = True
    return known


def test_without_communication_an_agent_knows_only_its_own_scans():
    for seed in range(6):
        team = TeamSimulation(world("HARD", seed), [AGENT] * 4, get_goal("map-water"), seed=seed)
        run_team_operation(team, [make_controller("random") for _ in range(4)])
        for sim in team.sims:
            assert np.array_equal(sim.known_mask().reshape(len(sim.element_types), -1), own_scans(sim))


def test_with_full_communication_every_agent_holds_the_one_shared_map_after_every_step():
    for seed in range(4):
        team = TeamSimulation(world("HARD", seed), [AGENT] * 4, get_goal("map-water"), seed=seed, communication="full")
        team.reset()
        controllers = [make_controller("random") for _ in range(4)]
        for sim, controller in zip(team.sims, controllers):
            controller.setup(12, 12, sim.controller_rng)
        while team.end is None:
            team.step(
                [
                    None if s.end else c.select_action(s.valid_actions(), s.state())
                    for s, c in zip(team.sims, controllers)
                ]
            )
            union = np.any([own_scans(sim) for sim in team.sims], axis=0)
            for sim in team.sims:
                assert np.array_equal(sim.known_mask().reshape(union.shape), union)


def test_range_communication_passes_knowledge_only_between_agents_within_range():
    w = world("HARD", 4)
    far = [(0, 0), (11, 11)]
    team = TeamSimulation(w, [AGENT, AGENT], get_goal("map-water"), seed=4, starts=far, communication="range:3")
    team.reset()
    team.step(["scan:elevation", "scan:water"])
    a, b = team.sims
    assert not (a.known_mask() & b.known_mask()).any()  # 15.6 cells apart: nothing passed
    near = TeamSimulation(
        w, [AGENT, AGENT], get_goal("map-water"), seed=4, starts=[(5, 5), (5, 7)], communication="range:3"
    )
    near.reset()
    near.step(["scan:elevation", "scan:water"])
    a, b = near.sims
    assert np.array_equal(a.known_mask(), b.known_mask()) and a.known_mask().any()


def test_a_message_budget_limits_the_cells_passed_each_step():
    w = world("HARD", 4)
    team = TeamSimulation(
        w,
        [AGENT, AGENT],
        get_goal("map-water"),
        seed=4,
        starts=[(5, 5), (5, 7)],
        communication=Communication.parse("range:3", budget=5),
    )
    team.reset()
    team.step(["scan:elevation", "scan:elevation"])
    a, b = team.sims
    own_a, own_b = own_scans(a).sum(), own_scans(b).sum()
    assert a.known_mask().sum() - own_a <= 5 and b.known_mask().sum() - own_b <= 5
    for _ in range(60):  # the rest arrives over later steps
        if team.end is not None:
            break
        team.step(["scan:elevation", "scan:elevation"])
    assert np.array_equal(a.known_mask()[0], b.known_mask()[0])


class LegacyTeamMember(LegacySimulation):
    """The pre-tally state computation, also fed by messages: the reference a merged
    tally's state is checked against."""

    def receive(self, element, cells):
        e = self._element_row.get(element)
        if e is not None and cells.size:
            fresh = cells[~self._known[e, cells]]
            self._known_values[e, fresh] = 1.0
            self._known_values[self._n + e, fresh] = self._truth[e, fresh]
        return super().receive(element, cells)


@pytest.mark.parametrize("communication", ["full", "range:4"])
def test_states_built_from_merged_maps_equal_the_reference_computation(communication):
    for seed in range(3):
        w = world("HARD", seed)
        runs = []
        for kind in (Simulation, LegacyTeamMember):
            team = TeamSimulation(
                w, [AGENT] * 3, get_goal("map-water"), seed=seed, communication=communication, simulation=kind
            )
            runs.append(run_team_operation(team, [make_controller("random") for _ in range(3)]))
        fast, reference = runs
        for mine, theirs in zip(fast.events, reference.events):
            assert [e.action for e in mine] == [e.action for e in theirs]
            for x, y in zip(mine, theirs):
                np.testing.assert_allclose(x.state.percent_known, y.state.percent_known, atol=1e-12)
                np.testing.assert_allclose(x.state.average_differential, y.state.average_differential, atol=1e-9)
                np.testing.assert_allclose(x.state.percent_known_in_range, y.state.percent_known_in_range, atol=1e-12)


def scrambled(w: World, keep: np.ndarray, rng: np.random.Generator) -> World:
    """`w` with every layer's value replaced at the cells outside `keep`."""
    layers = {}
    for name, layer in w.layers.items():
        values = layer.copy()
        noise = rng.uniform(np.nanmin(layer), np.nanmax(layer) + 1.0, size=layer.shape)
        values[~keep] = noise[~keep]
        layers[name] = values
    data = w.to_dict()
    out = World.from_dict(data)
    for name, values in layers.items():
        out.layers[name][...] = values
    return out


@pytest.mark.parametrize("communication", ["none", "full", "range:4"])
def test_no_decision_changes_when_every_cell_no_agent_knew_is_randomised(communication):
    changed_cells = 0
    for seed in range(5):
        w = world("HARD", seed)
        goal = "map-water"
        team = TeamSimulation(w, [AGENT] * 3, get_goal(goal), seed=seed, communication=communication)
        first = run_team_operation(team, [make_controller("heuristic") for _ in range(3)])
        known = np.zeros((w.height, w.width), dtype=bool)
        for sim in team.sims:
            known |= sim.known_mask().any(axis=0)
            for event in sim.events:  # a cell stood on, or next to, shapes the physics: keep it too
                r, c = event.row, event.col
                known[max(0, r - 1) : r + 2, max(0, c - 1) : c + 2] = True
        for a in first.agents:
            r, c = a["start"]
            known[max(0, r - 1) : r + 2, max(0, c - 1) : c + 2] = True
        known |= w.anomaly_mask()
        changed_cells += int((~known).sum())
        other = scrambled(w, known, np.random.default_rng(seed))
        starts = [tuple(a["start"]) for a in first.agents]
        again = TeamSimulation(
            other, [AGENT] * 3, get_goal(goal), seed=seed, communication=communication, starts=starts
        )
        second = run_team_operation(again, [make_controller("heuristic") for _ in range(3)])
        assert [[e.action for e in events] for events in first.events] == [
            [e.action for e in events] for events in second.events
        ]
    assert changed_cells > 0


def test_starts_are_distinct_and_drawn_from_each_agents_own_seed():
    w = world("EASY", 1)
    team = TeamSimulation(w, [AGENT] * 10, get_goal("find-human"), seed=5)
    starts = [sim.start for sim in team.sims]
    assert len(set(starts)) == 10
    assert starts[0] == Simulation(w, AGENT, get_goal("find-human"), seed=5).start
    assert agent_seed(5, 0) == 5 and len({agent_seed(5, k) for k in range(64)}) == 64
    again = TeamSimulation(w, [AGENT] * 10, get_goal("find-human"), seed=5)
    assert [sim.start for sim in again.sims] == starts


def test_bad_teams_are_refused_with_the_field_named():
    w = world("EASY", 1)
    with pytest.raises(Invalid, match="1 to 64 agents"):
        TeamSimulation(w, [], get_goal("find-human"))
    with pytest.raises(Invalid, match="1 to 64 agents"):
        TeamSimulation(w, [AGENT] * 65, get_goal("find-human"))
    with pytest.raises(Invalid, match=r"more agents .* than free start cells"):
        TeamSimulation(w, [AGENT] * 64, get_goal("find-human"))
    with pytest.raises(Invalid, match="share the start cell"):
        TeamSimulation(w, [AGENT] * 2, get_goal("find-human"), starts=[(1, 1), (1, 1)])
    with pytest.raises(Invalid, match="unknown communication model 'shout'"):
        Communication.parse("shout")
    with pytest.raises(Invalid, match=r"range must be .* at least 1"):
        Communication.parse("range:0.5")
    with pytest.raises(Invalid, match="range:R"):
        Communication.parse("range:far")
    with pytest.raises(Invalid, match="budget"):
        Communication.parse("full", budget=0)
    team = TeamSimulation(w, [AGENT] * 2, get_goal("find-human"))
    with pytest.raises(Invalid, match="one controller per agent"):
        run_team_operation(team, [make_controller("random")])


def test_find_human_completes_when_any_agent_reaches_the_human_and_names_it():
    found = 0
    for seed in range(10):
        w = world("MEDIUM", seed)
        team = TeamSimulation(w, [AGENT] * 4, get_goal("find-human"), seed=seed, communication="full")
        result = run_team_operation(team, [make_controller("heuristic-fh") for _ in range(4)])
        if result.end.reason == "goal":
            found += 1
            k = result.found_by
            assert k is not None and team.sims[k].goal_completion() == 1.0
            assert result.end.goal_completion == 1.0
            # every agent's long-term reward rests on the team's completion
            assert all(end.goal_completion == 1.0 for end in result.end.agents)
    assert found >= 3


class FakeView:
    """A TeamView stand-in: a known mask, a position, teammates and their claims."""

    def __init__(self, known, position, claims=None, teammates=()):
        self._known, self.position, self._claims, self._teammates = known, position, dict(claims or {}), list(teammates)
        self.claimed = None

    def known(self, element=None):
        return self._known

    def values(self, element):
        return None

    def teammates(self):
        return self._teammates

    def claims(self):
        return self._claims

    def claim(self, cell):
        self.claimed = cell


def test_the_frontier_heuristic_takes_the_frontier_away_from_a_teammates_claim():
    from scoutsim.controllers.frontier import FrontierController

    known = np.zeros((20, 20), dtype=bool)
    known[8:13, 8:13] = True  # a known square around the agent: frontiers on its rim
    controller = FrontierController("map-water")
    controller.setup(20, 20, np.random.default_rng(0))
    alone = controller._target(FakeView(known, (10, 10)))  # type: ignore[arg-type]
    assert alone is not None and known[alone]
    claimed = controller._target(FakeView(known, (10, 10), claims={1: alone}))  # type: ignore[arg-type]
    assert claimed is not None and max(abs(claimed[0] - alone[0]), abs(claimed[1] - alone[1])) > 3
    blocked = controller._target(FakeView(known, (10, 10), teammates=[(1, *alone)]))  # type: ignore[arg-type]
    assert blocked != alone


def test_the_frontier_heuristic_runs_in_teams_and_alone_as_a_team_of_one():
    from scoutsim.controllers.frontier import FrontierController

    alone = run_operation(Simulation(world(), AGENT, get_goal("map-water"), seed=1), FrontierController("map-water"))
    one = run_team_operation(
        TeamSimulation(world(), [AGENT], get_goal("map-water"), seed=1), [FrontierController("map-water")]
    )
    assert [e.to_dict() for e in alone.events] == [e.to_dict() for e in one.events[0]] and len(alone.events) > 3
    results = []
    for _ in range(2):
        team = TeamSimulation(world("HARD", 3), [AGENT] * 3, get_goal("map-water"), seed=3, communication="full")
        results.append(run_team_operation(team, [make_controller("frontier") for _ in range(3)]))
        assert team.claims == {}  # every claim is withdrawn at the end
    assert [[e.action for e in ev] for ev in results[0].events] == [[e.action for e in ev] for ev in results[1].events]
    assert results[0].end.goal_completion > 0
