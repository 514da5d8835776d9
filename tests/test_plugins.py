"""Third-party packages extend SCOUt with no edit to scoutsim (docs/extending.md).

The plugin package of docs/extending.md is built from that page's code blocks into a
temporary folder, installed with pip, and every component it adds (element type and
seed, sensor, anomaly, goal, controller) is used from `scout run`, `scout template`,
a real `scout serve` (components list, an operation) and the Gymnasium env. Each of
those runs in a subprocess with the install folder on PYTHONPATH, because
`scoutsim.registry.load_plugins` runs once per process and this test process has
loaded its plugins (none) already.
"""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import httpx
import numpy as np
import pytest

from scoutsim.agent.state import AgentState
from scoutsim.sim.observation import OBSERVATION_SIZE, encode

DOCS = Path(__file__).resolve().parents[1] / "docs"
SCOUT = [sys.executable, "-c", "from scoutsim.cli import main; main()"]
"""`scout` as the console script runs it (scoutsim.cli:main), in this interpreter."""

NEW_COMPONENTS = {
    "elements": "Radiation",
    "seeds": "Radiation",
    "sensors": "geiger",
    "anomalies": "Beacon",
    "goals": "find-beacon",
    "controllers": "beacon-seeker",
}


def doc_files(page: str, project: str) -> dict[str, str]:
    """The code blocks of a docs page marked `<!-- file: PROJECT/PATH -->`, by PATH."""
    text = (DOCS / page).read_text(encoding="utf-8")
    found = re.findall(r"<!-- file: ([^/\s]+)/(\S+) -->\n```[a-z]*\n(.*?)\n```", text, re.S)
    return {path: body + "\n" for folder, path, body in found if folder == project}


def install(package: Path, files: dict[str, str], target: Path) -> Path:
    """Write `files` under `package` and pip-install it into `target` (no network)."""
    for path, body in files.items():
        (package / path).parent.mkdir(parents=True, exist_ok=True)
        (package / path).write_text(body, encoding="utf-8")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--quiet",
            "--no-deps",
            "--no-build-isolation",
            "--no-index",
            "--disable-pip-version-check",
            "--target",
            str(target),
            str(package),
        ],
        check=True,
        capture_output=True,
        text=True,
    )
    return target


def environment(*sites: Path) -> dict[str, str]:
    env = os.environ.copy()
    env["PYTHONPATH"] = os.pathsep.join([*(str(s) for s in sites), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env["OMP_NUM_THREADS"] = "1"
    return env


def scout(env: dict[str, str], *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([*SCOUT, *args], env=env, capture_output=True, text=True, timeout=120)


@pytest.fixture(scope="module")
def plugin(tmp_path_factory):
    """The docs' scout-radiation package, installed: (environment, template path)."""
    root = tmp_path_factory.mktemp("plugin")
    files = doc_files("extending.md", "scout-radiation")
    assert {"pyproject.toml", "beacon.json", "scout_radiation/__init__.py"} <= set(files)
    assert {f"scout_radiation/{m}.py" for m in ("element", "sensor", "anomaly", "goal", "controller")} <= set(files)
    assert '[project.entry-points."scoutsim.plugins"]' in files["pyproject.toml"]
    site = install(root / "scout-radiation", files, root / "site")
    assert (site / "scout_radiation" / "controller.py").is_file()
    assert any(p.name.startswith("scout_radiation-") and p.suffix == ".dist-info" for p in site.iterdir())
    env = environment(site)
    env["SCOUT_WORKSPACE"] = str(root / "workspace.sqlite")
    return env, root / "scout-radiation" / "beacon.json"


@pytest.fixture(scope="module")
def broken_site(tmp_path_factory):
    """A package whose entry point raises when SCOUt loads it."""
    root = tmp_path_factory.mktemp("broken")
    files = {
        "pyproject.toml": textwrap.dedent(
            """\
            [build-system]
            requires = ["setuptools>=61"]
            build-backend = "setuptools.build_meta"

            [project]
            name = "scout-broken"
            version = "0.0.1"

            [project.entry-points."scoutsim.plugins"]
            broken = "scout_broken:register"

            [tool.setuptools]
            py-modules = ["scout_broken"]
            """
        ),
        "scout_broken.py": 'def register():\n    raise RuntimeError("the broken plugin is broken")\n',
    }
    return install(root / "scout-broken", files, root / "site")


def _package(tmp_path_factory, name: str, module: str, body: str) -> Path:
    root = tmp_path_factory.mktemp(name)
    files = {
        "pyproject.toml": textwrap.dedent(
            f"""\
            [build-system]
            requires = ["setuptools>=61"]
            build-backend = "setuptools.build_meta"

            [project]
            name = "scout-{name}"
            version = "0.0.1"

            [project.entry-points."scoutsim.plugins"]
            {name} = "{module}:register"

            [tool.setuptools]
            py-modules = ["{module}"]
            """
        ),
        f"{module}.py": textwrap.dedent(body),
    }
    return install(root / f"scout-{name}", files, root / "site")


SEED_CODE = """\
    from typing import ClassVar

    import numpy as np

    from scoutsim.world.elements import ELEMENTS, ElementType, register_element
    from scoutsim.world.seeds import ElementSeed


    def seed(element):
        class Flat(ElementSeed):
            def build_layer(self, height, width, scale, rng):
                return np.zeros((height, width))

        Flat.element = element
        Flat.__annotations__ = {"element": ClassVar[str]}
        return Flat
    """


@pytest.fixture(scope="module")
def clashing_site(tmp_path_factory):
    """A package that registers a good element, then one whose key is a built-in's."""
    body = (
        SEED_CODE
        + """\

    def register():
        register_element(ElementType("Smog", "smog", "ppm", 0.0, 100.0), seed("Smog"))
        register_element(ElementType("Water_Depth", "water_depth", "ft", 0.0, 10.0), seed("Water_Depth"))
    """
    )
    return _package(tmp_path_factory, "clash", "scout_clash", body)


@pytest.fixture(scope="module")
def seedless_site(tmp_path_factory):
    """A package that registers an element type with no seed."""
    body = (
        SEED_CODE
        + """\

    def register():
        ELEMENTS.register("Smoke", ElementType("Smoke", "smoke", "ppm", 0.0, 1000.0))
    """
    )
    return _package(tmp_path_factory, "seedless", "scout_seedless", body)


def test_a_plugin_element_that_clashes_with_a_built_in_is_refused_whole_and_built_ins_keep_working(
    clashing_site, tmp_path
):
    env = environment(clashing_site)
    env["SCOUT_WORKSPACE"] = str(tmp_path / "ws.sqlite")
    done = scout(env, "run", "--template", "EASY", "--json")
    assert done.returncode == 0, done.stderr
    assert done.stderr.strip().splitlines() == [
        "scout: plugin clash (scout_clash:register) not loaded: element type 'Water_Depth' clashes with the "
        "built-in element type 'Water Depth': a look-up of one would find the other; give it another name"
    ]
    for name in ("HARD", "MEDIUM"):  # every built-in template still builds
        built = scout(env, "world", "build", "--template", name, "--seed", "1", "-o", str(tmp_path / f"{name}.json"))
        assert built.returncode == 0, built.stderr
    probe = (
        "from scoutsim.world.elements import ELEMENTS\n"
        "e = ELEMENTS.entry('water_depth'); print(e.name, e.source, 'Smog' in ELEMENTS)"
    )
    looked = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, timeout=120)
    assert looked.stdout.split() == ["Water", "Depth", "scoutsim", "False"], looked.stderr  # Smog went with it


def test_an_element_registered_without_a_seed_is_refused_by_template_check(seedless_site, tmp_path):
    env = environment(seedless_site)
    template = tmp_path / "smoke.json"
    template.write_text(json.dumps({"name": "SMOKY", "height": 6, "width": 6, "elements": ["Elevation", "Smoke"]}))
    done = scout(env, "template", "check", str(template))
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "'Smoke' has no seed registered" in lines[0] and "smoke.json" in lines[0], lines


# ---------------- the command line ----------------


def test_scout_run_uses_the_plugins_template_sensor_goal_and_controller(plugin):
    env, template = plugin
    runs = []
    for seed in (0, 3):
        done = scout(
            env,
            "run",
            "--template",
            str(template),
            "--goal",
            "find-beacon",
            "--controller",
            "beacon-seeker",
            "--sensors",
            "elevation,geiger",
            "--seed",
            str(seed),
            "--json",
        )
        assert done.returncode == 0, done.stderr
        assert "not loaded" not in done.stderr
        runs.append(json.loads(done.stdout))
    for summary in runs:
        assert summary["template"] == "BEACON"
        assert summary["goal"] == "find-beacon"
        assert summary["controller"] == "beacon-seeker"
        assert summary["sensors"] == ["elevation", "geiger"]
        # the seeker climbs the Beacon's radiation: every run ends by the goal, quickly
        assert summary["end_reason"] == "goal" and summary["goal_completion"] == 100.0
        assert 1 <= summary["actions"] <= 60
    again = scout(
        env, "run", "-t", str(template), "-g", "find-beacon", "-c", "beacon-seeker", "--sensors", "elevation,geiger"
    )
    assert again.returncode == 0, again.stderr
    assert "find-beacon on BEACON" in again.stdout and "beacon-seeker" in again.stdout


def test_scout_template_schema_and_check_know_the_new_element_seed_and_anomaly(plugin):
    env, template = plugin
    done = scout(env, "template", "schema")
    assert done.returncode == 0, done.stderr
    schema = json.loads(done.stdout)
    text = json.dumps(schema)
    assert '"Radiation"' in text and '"Beacon"' in text
    assert "Background" in text and "Strength" in text and "uSv/h" in text
    checked = scout(env, "template", "check", str(template))
    assert checked.returncode == 0, checked.stderr + checked.stdout
    wrong = json.loads(template.read_text())
    wrong["anomalies"][0]["Strength"] = {"value": 5, "unit": "mSv/h"}
    bad = template.with_name("wrong.json")
    bad.write_text(json.dumps(wrong))
    refused = scout(env, "template", "check", str(bad))
    assert refused.returncode != 0 and "Strength" in refused.stderr + refused.stdout


def test_without_the_plugin_its_components_are_unknown(plugin, tmp_path):
    env, template = plugin
    plain = {k: v for k, v in env.items() if k != "PYTHONPATH"}
    done = scout(plain, "run", "--template", str(template), "--goal", "find-beacon", "--json")
    assert done.returncode == 2 and "unknown goal 'find-beacon'" in done.stderr
    checked = scout(plain, "template", "check", str(template))
    assert checked.returncode == 2 and "Radiation" in checked.stderr


def test_a_goal_and_a_controller_are_one_file_each(tmp_path):
    files = doc_files("extending.md", "scout-corner")
    assert set(files) == {"pyproject.toml", "scout_corner.py", "scout_sweep.py"}
    site = install(tmp_path / "scout-corner", files, tmp_path / "site")
    env = environment(site)
    env["SCOUT_WORKSPACE"] = str(tmp_path / "ws.sqlite")
    done = scout(
        env, "run", "-t", "EASY", "-g", "reach-corner", "-c", "sweep", "--max-actions", "200", "--seed", "1", "--json"
    )
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    assert summary["goal"] == "reach-corner" and summary["controller"] == "sweep"
    assert summary["goal_completion"] in (0.0, 100.0)
    assert summary["end_reason"] in ("goal", "health", "energy", "action-cap") and 1 <= summary["actions"] <= 200


# ---------------- the server ----------------


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_scout_serve_lists_and_runs_the_plugins_components(plugin, tmp_path):
    env, template = plugin
    port = _free_port()
    server = subprocess.Popen(
        [*SCOUT, "--workspace", str(tmp_path / "ws.sqlite"), "serve", "--port", str(port), "--log-level", "warning"],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                components = httpx.get(base + "/api/components", timeout=5).json()
                break
            except httpx.TransportError:
                assert server.poll() is None, server.communicate()[1]
                assert time.monotonic() < deadline, "scout serve did not answer within 60 s"
                time.sleep(0.2)
        for kind, name in NEW_COMPONENTS.items():
            assert name in [item["name"] for item in components[kind]], (kind, name)
        element = next(e for e in components["elements"] if e["name"] == "Radiation")
        assert element["key"] == "radiation" and element["unit"] == "uSv/h" and element["has_seed"]
        sensor = next(s for s in components["sensors"] if s["name"] == "geiger")
        assert sensor["element_type"] == "Radiation"
        seeker = next(c for c in components["controllers"] if c["name"] == "beacon-seeker")
        assert seeker["served"] is True
        beacon = httpx.get(base + "/api/components/anomalies/Beacon", timeout=10).json()
        assert "Strength" in json.dumps(beacon)
        schema = httpx.get(base + "/api/templates/schema", timeout=10).json()
        assert "Beacon" in json.dumps(schema)

        body = {
            "template": json.loads(template.read_text()),
            "seed": 3,
            "goal": "find-beacon",
            "controller": "beacon-seeker",
            "sensors": ["elevation", "geiger"],
        }
        reply = httpx.post(base + "/api/operations/run", json=body, timeout=60)
        assert reply.status_code == 200, reply.text
        answer = reply.json()
        log = answer["log"]
        assert log["goal"] == "find-beacon" and log["controller"] == "beacon-seeker"
        assert log["sensors"] == ["elevation", "geiger"] and "Radiation" in log["world"]["layers"]
        assert [a["anomaly"] for a in log["world"]["anomalies"]] == ["Beacon"]
        assert any(e["action"] == "scan:geiger" for e in log["events"])
        assert answer["summary"]["end_reason"] == "goal" and answer["summary"]["goal_completion"] == 100.0
        assert answer["knowledge"]["elements"] == ["Elevation", "Radiation"]
        saved = httpx.post(base + "/api/templates", json={"template": body["template"]}, timeout=30)
        assert saved.status_code == 201, saved.text
        by_name = httpx.post(base + "/api/operations/run", json={**body, "template": "BEACON"}, timeout=60)
        assert by_name.status_code == 200 and by_name.json()["summary"] == answer["summary"]
    finally:
        server.send_signal(signal.SIGINT)
        _, stderr = server.communicate(timeout=30)
    assert "not loaded" not in stderr


# ---------------- the Gymnasium environment ----------------

GYM_SCRIPT = """
import json, sys
import numpy as np
from scoutsim.gym import ScoutEnv
from scoutsim.sim.observation import OBSERVATION_SIZE

env = ScoutEnv(template=sys.argv[1], goal="find-beacon", sensors="elevation,geiger", max_steps=2000)
observation, info = env.reset(seed=0)
rng = np.random.default_rng(0)
steps, terminated, truncated = 0, False, False
while not (terminated or truncated):
    action = int(rng.choice(np.flatnonzero(info["action_mask"])))
    observation, reward, terminated, truncated, info = env.step(action)
    assert observation.shape == (OBSERVATION_SIZE,) and np.isfinite(observation).all()
    assert np.isfinite(reward)
    steps += 1
print(json.dumps({
    "steps": steps, "terminated": terminated, "end_reason": info.get("end_reason"),
    "goal_completion": info["goal_completion"], "layers": sorted(env.world.layers),
    "anomalies": [a.kind for a in env.world.anomalies], "sensors": [s.name for s in env.agent.sensors],
    "elevation_slot": float(observation[2]), "water_slot": float(observation[27]),
}))
"""


def test_the_gymnasium_env_runs_an_episode_with_the_plugins_components(plugin):
    env, template = plugin
    done = subprocess.run(
        [sys.executable, "-c", GYM_SCRIPT, str(template)], env=env, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result["terminated"] and result["end_reason"] in ("goal", "energy", "health")
    assert 0.0 <= result["goal_completion"] <= 100.0
    assert result["layers"] == ["Elevation", "Radiation"] and result["anomalies"] == ["Beacon"]
    assert result["sensors"] == ["elevation", "geiger"]
    assert result["elevation_slot"] == 1.0 and result["water_slot"] == 0.0


MASK_SCRIPT = """
import json, sys
import numpy as np
from scoutsim.controllers.base import make_controller
from scoutsim.controllers.policy import ControllerAgent
from scoutsim.gym import ScoutEnv

env = ScoutEnv(template=sys.argv[1], goal="find-beacon", sensors="geiger", max_steps=3000, energy=4.0)
rng = np.random.default_rng(1)
live_masks, only_geiger, geiger_chosen, reasons = 0, 0, 0, []
for episode in range(12):
    observation, info = env.reset(seed=episode)
    done = False
    while not done:
        mask = info["action_mask"]
        assert mask.shape == (len(env.actions),) and mask.any(), (episode, info)
        live_masks += 1
        only_geiger += int(mask.sum() == 1 and mask[env.actions.index("scan:geiger")] == 1)
        action = int(rng.choice(np.flatnonzero(mask)))
        geiger_chosen += int(env.actions[action] == "scan:geiger")
        observation, reward, terminated, truncated, info = env.step(action)
        assert not info["invalid_action"]
        done = terminated or truncated
    reasons.append(info.get("end_reason"))
agents = {}
env = ScoutEnv(template=sys.argv[1], goal="find-beacon", sensors="elevation,geiger", max_steps=3000)
for name in ("random", "beacon-seeker"):
    agent = ControllerAgent(make_controller(name))
    observation, info = env.reset(seed=2)
    done, steps = False, 0
    while not done:
        observation, reward, terminated, truncated, info = env.step(agent.act(env))
        assert not info["invalid_action"]
        done, steps = terminated or truncated, steps + 1
    agents[name] = [steps, info.get("end_reason")]
print(json.dumps({"actions": list(ScoutEnv(template=sys.argv[1], goal="find-beacon", sensors="geiger").actions), "live_masks": live_masks, "only_geiger": only_geiger,
                  "geiger_chosen": geiger_chosen, "reasons": reasons, "agents": agents}))
"""


def test_a_plugin_sensor_has_an_action_of_its_own_and_no_live_mask_is_empty(plugin):
    env, template = plugin
    done = subprocess.run(
        [sys.executable, "-c", MASK_SCRIPT, str(template)], env=env, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr[-3000:]
    result = json.loads(done.stdout)
    assert result["actions"][8:] == ["scan:geiger"] and len(result["actions"]) == 9  # the thesis's 8 keep their index
    assert result["geiger_chosen"] > 0 and result["only_geiger"] > 0  # the case that was an all-zero mask
    assert all(reason in ("goal", "energy", "health") for reason in result["reasons"]), result["reasons"]
    assert result["agents"]["beacon-seeker"][1] == "goal" and result["agents"]["random"][1] is not None


# ---------------- a broken plugin ----------------


def test_a_broken_plugin_is_a_warning_naming_it_and_builtins_keep_working(broken_site, tmp_path):
    env = environment(broken_site)
    env["SCOUT_WORKSPACE"] = str(tmp_path / "ws.sqlite")
    done = scout(env, "run", "--template", "EASY", "--controller", "heuristic", "--json")
    assert done.returncode == 0, done.stderr
    said = [line for line in done.stderr.splitlines() if "broken" in line]
    assert said == ["scout: plugin broken (scout_broken:register) not loaded: the broken plugin is broken"], done.stderr
    assert "Warning" not in done.stderr and ".py:" not in done.stderr  # no source path, no warning category
    summary = json.loads(done.stdout)
    assert summary["controller"] == "heuristic" and 0.0 <= summary["goal_completion"] <= 100.0


def test_a_broken_plugin_does_not_stop_a_good_one(plugin, broken_site):
    env, template = plugin
    both = {**env, "PYTHONPATH": os.pathsep.join([env["PYTHONPATH"], str(broken_site)])}
    done = scout(
        both, "run", "-t", str(template), "-g", "find-beacon", "-c", "beacon-seeker", "--sensors", "geiger", "--json"
    )
    assert done.returncode == 0, done.stderr
    assert "scout: plugin broken (scout_broken:register) not loaded" in done.stderr and "radiation" not in done.stderr
    assert json.loads(done.stdout)["controller"] == "beacon-seeker"


# ---------------- scoutsim's side: what made the plugin work ----------------


def _state(elements: tuple[str, ...], values: dict[str, float]) -> AgentState:
    n = len(elements)

    def rows(fill):
        return np.array([[fill(e, q) for q in range(4)] for e in elements], dtype=float)

    return AgentState(
        row=2,
        col=3,
        health=90.0,
        energy=80.0,
        element_types=elements,
        indicator=np.array([e == "Decibel" for e in elements]),
        hazard=np.array([e != "Decibel" for e in elements]),
        percent_known_in_range=np.array([values[e] for e in elements]),
        percent_known=rows(lambda e, q: values[e] / (q + 1)),
        average_differential=rows(lambda e, q: np.nan if q == 3 else values[e] * (q - 1) * 7),
        immediate_differential=rows(lambda e, q: np.nan if q == 0 else values[e] * q * 3),
        immediate_values=np.where(np.arange(4) == 0, np.nan, 1.0)[None, :].repeat(n, axis=0),
    )


def test_the_observation_skips_an_element_without_a_slot_and_keeps_the_thesis_slots():
    values = {"Elevation": 0.5, "Water Depth": 0.25, "Decibel": 0.75, "Radiation": 0.9}
    thesis = ("Elevation", "Water Depth", "Decibel")
    plain = encode(_state(thesis, values))
    for elements in (
        ("Elevation", "Water Depth", "Decibel", "Radiation"),
        ("Radiation", "Elevation", "Water Depth", "Decibel"),
    ):
        assert np.array_equal(encode(_state(elements, values)), plain)
    only = encode(_state(("Radiation",), values))
    assert only.shape == (OBSERVATION_SIZE,) and np.count_nonzero(only[2:]) == 0
    assert plain[2] == 1.0 and plain[2 + 25 * 2] == 0.0  # elevation present, temperature absent


def test_a_field_in_a_unit_scoutsim_does_not_list_accepts_that_unit_only():
    from pydantic import TypeAdapter, ValidationError

    from scoutsim.world.quantities import Measure

    field = TypeAdapter(Measure("uSv/h", 0.1, "dose rate", ge=0, le=10))
    assert field.validate_python({"value": 2, "unit": "uSv/h"}) == 2.0
    assert field.validate_python({"value": 2, "unit": "USV/H"}) == 2.0
    assert field.validate_python(3) == 3.0
    with pytest.raises(ValidationError, match="not accepted"):
        field.validate_python({"value": 2, "unit": "mSv/h"})
    assert field.json_schema()["x-units-accepted"] == ["uSv/h", "usv/h"]
    assert TypeAdapter(Measure("ft", 1, "x")).validate_python({"value": 1, "unit": "feet"}) == 1.0


def test_plugins_wait_until_scoutsim_modules_are_imported(tmp_path):
    """A registry read while a built-in module is still being imported (a seed's
    registration checks the element registry) must not load plugins yet: a plugin
    importing scoutsim then would meet half-defined modules."""
    package = tmp_path / "probe"
    files = {
        "pyproject.toml": textwrap.dedent(
            """\
            [build-system]
            requires = ["setuptools>=61"]
            build-backend = "setuptools.build_meta"

            [project]
            name = "scout-probe"
            version = "0.0.1"

            [project.entry-points."scoutsim.plugins"]
            probe = "scout_probe:register"

            [tool.setuptools]
            py-modules = ["scout_probe"]
            """
        ),
        "scout_probe.py": textwrap.dedent(
            """\
            SEEN = {}


            def register():
                from scoutsim.agent.sensors import SENSORS, resolve_sensors
                from scoutsim.sim.goals import GOALS
                from scoutsim.world.elements import ELEMENTS

                SEEN["elements"] = ELEMENTS.names()
                SEEN["sensors"] = SENSORS.names()
                SEEN["goals"] = GOALS.names()
                resolve_sensors("elevation,water")
            """
        ),
    }
    site = install(package, files, tmp_path / "site")
    script = (
        "import json, warnings; warnings.simplefilter('error');"
        "from scoutsim.world import build_world, load_builtin_template;"
        "build_world(load_builtin_template('EASY'), 0);"
        "from scoutsim.sim.goals import GOALS; GOALS.names();"
        "import scout_probe; print(json.dumps(scout_probe.SEEN))"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], env=environment(site), capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    seen = json.loads(done.stdout)
    assert len(seen["elements"]) == 6 and seen["sensors"] == ["elevation", "water", "temperature", "decibel"]
    assert seen["goals"] == ["find-human", "map-water", "coverage"]


# ---------------- docs/controllers.md ----------------


def test_the_controllers_page_registration_example_runs():
    from scoutsim.controllers import CONTROLLERS

    text = (DOCS / "controllers.md").read_text(encoding="utf-8")
    blocks = [b for b in re.findall(r"```python\n(.*?)```", text, re.S) if "@register_controller(" in b]
    assert len(blocks) == 1
    namespace: dict = {"__name__": "controllers_md"}
    try:
        exec(compile(blocks[0], "docs/controllers.md", "exec"), namespace)
        assert "first" in CONTROLLERS
        assert namespace["controller"].last is True
        assert namespace["result"].summary["actions"] == 50
        assert namespace["result"].metadata["controller"] == "first"
    finally:
        if "first" in CONTROLLERS:
            CONTROLLERS.unregister("first")
