"""The bad-input corpus (``bad_inputs/cases.toml``): every command, one error line, exit 2.

Each case fails before any computation: the runner forbids the simulation and the
placement search, so a case that would compute fails the test instead of taking time.
"""

import tomllib
from pathlib import Path

import pytest

from flexdamp.cli import app, main

CASES = tomllib.loads((Path(__file__).parent / "bad_inputs" / "cases.toml").read_text(encoding="utf-8"))["case"]


def _id(case) -> str:
    return " ".join(case["argv"])[:60] + (f" [{case['scenario'].strip()[:40]}]" if "scenario" in case else "") + \
        (f" ({case['note']})" if "note" in case else "")


@pytest.fixture
def no_computation(monkeypatch):
    import flexdamp.explore.placement as placement
    import flexdamp.explore.sweep as sweep
    import flexdamp.simulate as simulate_pkg
    import flexdamp.study.cases as cases

    def forbidden(*a, **k):
        raise AssertionError("bad input reached a computation")

    monkeypatch.setattr(cases, "simulate", forbidden)
    monkeypatch.setattr(simulate_pkg, "simulate", forbidden)
    monkeypatch.setattr(placement, "place", forbidden)
    monkeypatch.setattr(sweep, "run_all", forbidden)


@pytest.mark.parametrize("case", CASES, ids=[_id(c) for c in CASES])
def test_bad_input(case, tmp_path, capsys, monkeypatch, no_computation):
    d = tmp_path / "d"
    d.mkdir()
    (tmp_path / "plain.txt").write_text("a file, not a folder")
    (tmp_path / "list.json").write_text("[1, 2]")
    subs = {"{dir}": str(d), "{file}": str(tmp_path / "plain.txt"), "{json_list}": str(tmp_path / "list.json")}
    for key in ("scenario", "spec"):
        if key in case:
            path = tmp_path / f"{key}.toml"
            path.write_text(case[key], encoding="utf-8")
            subs["{" + key + "}"] = str(path)
    argv = []
    for a in case["argv"]:
        for k, v in subs.items():
            a = a.replace(k, v)
        argv.append(a)
    for k, v in case.get("env", {}).items():
        monkeypatch.setenv(k, v)
    monkeypatch.chdir(tmp_path)  # default output folders land here
    rc = main(argv)
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert "Traceback" not in err
    assert rc == 2, (rc, err)
    assert len(lines) == 1, err
    field = case["field"]
    for k, v in subs.items():
        field = field.replace(k, v)
    assert lines[0].startswith(f"error: {field}: "), lines[0]


def test_the_corpus_covers_every_command():
    import typer

    commands = {c.name or c.callback.__name__ for c in app.registered_commands}
    covered = {c["argv"][0] for c in CASES}
    assert commands <= covered, commands - covered
    assert len(CASES) >= 100
    assert typer  # the app is typer's
