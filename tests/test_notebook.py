"""SCOUt in a notebook: World, Template, an operation result and an evaluation table
render themselves as HTML, `scoutsim.plot` draws a layer and a path in one call, an
evaluation converts to DataFrames, and every code cell of examples/quickstart.ipynb
runs (in process, as a kernel would run them in order)."""

from __future__ import annotations

import itertools
import json
import sys
import types
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

from scoutsim.compose import OperationConfig, build_operation
from scoutsim.errors import ScoutError
from scoutsim.notebook import EvaluationTable, evaluate
from scoutsim.plot import path_cells, plot
from scoutsim.world import build_world, load_builtin_template

NOTEBOOK = Path(__file__).resolve().parents[1] / "examples" / "quickstart.ipynb"


@pytest.fixture(scope="module")
def operation():
    op = build_operation(OperationConfig.of(template="EASY", seed=3, goal="find-human", controller="heuristic-fh"))
    return op, op.run()


def test_a_world_and_a_template_show_their_contents():
    template = load_builtin_template("EASY")
    world = build_world(template, seed=3)
    page = world._repr_html_()
    assert f"{world.height} × {world.width} cells" in page and "data:image/png;base64," in page
    for name, layer in world.layers.items():
        assert f"<td style='border:1px solid #ccc;padding:2px 8px;text-align:left'>{name}</td>" in page
        assert f"{float(layer.max()):.2f}" in page
    human = next(a for a in world.anomalies if a.kind == "Human")
    assert f"({human.cells[0][0]}, {human.cells[0][1]})" in page
    shown = template._repr_html_()
    assert "Template EASY" in shown and all(element in shown for element in template.elements)


def test_an_operation_result_shows_its_measures_and_its_end(operation):
    _, result = operation
    page = result._repr_html_()
    assert f"Operation: {len(result.events)} events" in page
    assert f"{result.summary['goal_completion']:.2f}" in page and result.summary["end_reason"] in page


def test_the_path_runs_from_the_start_through_each_cell_the_agent_reached(operation):
    op, result = operation
    cells = path_cells(result)
    assert cells[0] == tuple(result.metadata["start"]) == op.sim.start
    assert cells[-1] == (result.events[-1].row, result.events[-1].col)
    assert all(abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1 for a, b in itertools.pairwise(cells))
    ax = plot(op.world, "Water Depth", result)
    line = ax.lines[-1]
    assert list(zip(line.get_ydata(), line.get_xdata(), strict=True)) == cells
    assert ax.images[0].get_cmap().name == "Blues"
    with pytest.raises(ScoutError, match="no layer 'Radiation'"):
        plot(op.world, "Radiation")


def test_an_evaluation_is_scout_evaluates_and_shows_its_intervals():
    table = evaluate(["random", "heuristic-fh"], templates=["EASY"], worlds=6, per_world=2, seed=4)
    assert isinstance(table, EvaluationTable) and len(table.rows) == 2 * 6 * 2
    heuristic = next(r for r in table.averages if r["controller"] == "heuristic-fh")
    mine = [r.goal_completion for r in table.rows if r.controller == "heuristic-fh"]
    assert heuristic["goal_completion"] == pytest.approx(sum(mine) / len(mine))
    low, high = heuristic["goal_completion_ci95"]
    assert f"{heuristic['goal_completion']:.1f} [{low:.1f}, {high:.1f}]" in table._repr_html_()
    worlds = {(r.world_seed, r.seed) for r in table.rows if r.controller == "random"}
    assert worlds == {(r.world_seed, r.seed) for r in table.rows if r.controller == "heuristic-fh"}


def test_an_evaluation_becomes_dataframes(monkeypatch):
    table = evaluate(["random"], templates=["EASY"], worlds=3, per_world=1)
    made: list[list[dict]] = []
    fake = types.ModuleType("pandas")
    fake.DataFrame = lambda records: made.append(records) or records  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "pandas", fake)
    averages = table.to_dataframe()
    assert averages[0]["goal_completion_low"] == table.averages[0]["goal_completion_ci95"][0]
    assert "goal_completion_ci95" not in averages[0]
    rows = table.rows_dataframe()
    assert len(rows) == 3 and rows[0]["controller"] == "random"
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ScoutError, match="pip install pandas"):
        table.to_dataframe()


def test_every_cell_of_the_quickstart_notebook_runs_and_its_results_render():
    notebook = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    code = [cell for cell in notebook["cells"] if cell["cell_type"] == "code"]
    assert len(code) >= 5
    namespace: dict = {}
    shown = []
    for cell in code:
        source = "".join(cell["source"])
        *body, last = source.strip().splitlines()
        exec("\n".join(body), namespace)  # the notebook's own cells, run as a kernel runs them
        try:
            shown.append(eval(last, namespace))  # a cell's last expression is what it shows
        except SyntaxError:
            exec(last, namespace)
    pages = [value._repr_html_() for value in shown if hasattr(value, "_repr_html_")]
    assert len(pages) >= 4 and all(page.startswith("<") for page in pages)
    assert isinstance(namespace["table"], EvaluationTable) and namespace["ax"].lines
