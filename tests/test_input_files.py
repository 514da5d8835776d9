"""Every file the command line reads refuses what is not such a file with one line,
`error: FILE: what is wrong`, and exit status 2 — never a traceback: non-UTF-8 text,
binary data, JSON nested too deeply, malformed JSON or TOML, oversized input, a
directory, a missing file. The command line's own errors read the same way."""

from __future__ import annotations

import pytest

from scoutsim import files
from scoutsim.cli import main

BAD = {
    "latin-1": b'{"name": "20 \xb0C"}',
    "binary": b"\x7fELF\x02\x01\x01\x00\x00\x00",
    "deep": b"[" * 100_000 + b"]" * 100_000,
    "malformed": b'{"name": "x",',
}
WHAT_IS_WRONG = {
    "latin-1": "not UTF-8 text (byte 0xb0 at offset 13)",
    "binary": "binary data (a NUL byte at offset 7)",
    "deep": "nested too deeply",
    "malformed": "not valid JSON",
}

# (kind, the command with FILE where the file goes)
COMMANDS = [
    ("template", ["template", "check", "FILE"]),
    ("template", ["world", "build", "--template", "FILE", "--seed", "1"]),
    ("world file", ["world", "show", "FILE"]),
    ("world file", ["run", "--world", "FILE"]),
    ("operation log", ["world", "show", "--log", "FILE"]),
    ("experiment spec", ["experiment", "show", "FILE"]),
    ("heuristic config", ["run", "--controller", "heuristic-fh:FILE"]),
    ("weights file", ["train", "--memory", "MEMORY", "--weights", "FILE", "--iterations", "1"]),
]


def _run(argv, capsys):
    with pytest.raises(SystemExit) as done:
        main(argv)
    captured = capsys.readouterr()
    return done.value.code, captured.err.strip().splitlines()


@pytest.mark.parametrize("kind,command", COMMANDS, ids=[" ".join(c[:2]) + f" ({k})" for k, c in COMMANDS])
@pytest.mark.parametrize("content", list(BAD))
def test_a_bad_file_is_one_line_naming_it_and_exit_2(kind, command, content, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("SCOUT_WORKSPACE", str(tmp_path / "ws.sqlite"))
    monkeypatch.chdir(tmp_path)
    suffix = ".json"
    bad = tmp_path / f"bad-{content}{suffix}"
    bad.write_bytes(BAD[content])
    argv = [str(bad) if part == "FILE" else part for part in command]
    argv = [f"heuristic-fh:{bad}" if part == "heuristic-fh:FILE" else part for part in argv]
    argv = [str(tmp_path / "m.scoutmem") if part == "MEMORY" else part for part in argv]
    code, lines = _run(argv, capsys)
    assert code == 2
    assert len(lines) == 1, lines
    assert lines[0].startswith("error: ") and str(bad) in lines[0], lines
    assert WHAT_IS_WRONG[content] in lines[0], lines
    assert not (tmp_path / "m.scoutmem").exists()  # nothing written on a refused input


@pytest.mark.parametrize(
    "argv_of,what",
    [
        (lambda d: ["template", "check", str(d)], "a directory, not a template"),
        (lambda d: ["template", "check", str(d / "missing.json")], "No such file or directory"),
        (lambda d: ["world", "show", str(d / "missing.json")], "No such file or directory"),
    ],
)
def test_a_directory_or_a_missing_file_is_one_line(argv_of, what, tmp_path, capsys):
    code, lines = _run(argv_of(tmp_path), capsys)
    assert code == 2 and len(lines) == 1 and what in lines[0], lines


def test_an_oversized_file_is_refused_before_it_is_read(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(files, "MAX_INPUT_BYTES", 100)
    big = tmp_path / "big.json"
    big.write_text('{"name": "' + "x" * 200 + '"}', encoding="utf-8")
    code, lines = _run(["template", "check", str(big)], capsys)
    assert code == 2 and len(lines) == 1
    assert f"{big}: 212 bytes, more than a template may have (100)" in lines[0]


def test_a_spec_in_bad_toml_is_one_line(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text("name = [unclosed\n", encoding="utf-8")
    code, lines = _run(["experiment", "show", str(spec)], capsys)
    assert code == 2 and len(lines) == 1 and f"{spec}: not valid TOML" in lines[0], lines


@pytest.mark.parametrize(
    "argv,says",
    [
        (["run", "--seed", "abc"], "Invalid value for '--seed'"),
        (["run", "--no-such-option"], "No such option: --no-such-option"),
        (["no-such-command"], "No such command 'no-such-command'"),
    ],
)
def test_command_line_errors_are_one_line_with_the_help_to_read(argv, says, capsys):
    code, lines = _run(argv, capsys)
    assert code == 2 and len(lines) == 1, lines
    assert lines[0].startswith("error: ") and says in lines[0] and "--help')" in lines[0]


def test_version_needs_no_command(capsys):
    from scoutsim import __version__

    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    assert capsys.readouterr().out.strip() == f"scoutsim {__version__}"


def test_a_utf8_file_with_a_byte_order_mark_reads(tmp_path):
    path = tmp_path / "t.json"
    path.write_bytes(b'\xef\xbb\xbf{"a": "20 \xc2\xb0C"}')
    assert files.read_json(path, "template") == {"a": "20 °C"}


def test_every_shipped_template_and_spec_validates_against_the_published_schemas(capsys):
    """The schemas `scout template schema` and `scout experiment schema` print accept
    every built-in template and spec (a client validating with them agrees with us)."""
    import json
    import tomllib
    from importlib import resources

    import jsonschema

    from scoutsim.experiments.specs import builtin_specs
    from scoutsim.world.template import BUILTIN_TEMPLATES

    schemas = {}
    for group in ("template", "experiment"):
        with pytest.raises(SystemExit) as done:
            main([group, "schema"])
        assert done.value.code == 0
        schemas[group] = jsonschema.Draft202012Validator(json.loads(capsys.readouterr().out))
    for name in BUILTIN_TEMPLATES:
        data = json.loads(resources.files("scoutsim.data.templates").joinpath(f"{name}.json").read_text("utf-8"))
        assert [e.message for e in schemas["template"].iter_errors(data)] == [], name
    names = builtin_specs()
    assert len(names) >= 30
    for name in names:
        data = tomllib.loads(resources.files("scoutsim.data.specs").joinpath(f"{name}.toml").read_text("utf-8"))
        assert [e.message for e in schemas["experiment"].iter_errors(data)] == [], name
    # and the schemas do refuse: a template with a string where a number goes
    assert not schemas["template"].is_valid({"name": "X", "height": "tall"})


@pytest.mark.parametrize("name", ["abc\n", "", "-abc", "a" * 65, "a/b", "a..b"])
def test_a_workspace_name_is_refused_unless_it_matches_the_whole_pattern(name):
    from scoutsim.errors import InvalidName
    from scoutsim.store.workspace import check_name

    with pytest.raises(InvalidName):
        check_name(name)
    assert check_name("easy-3.v2") == "easy-3.v2"
