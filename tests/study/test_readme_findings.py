"""The README's sentences on the findings and the sensitivity are the report's, generated from a study run."""

import re
from pathlib import Path

import pytest

from flexdamp.scenario import load_scenario
from flexdamp.study.report import build_results, sensitivity_sentence, verdict_sentence
from flexdamp.study.results import run_study
from flexdamp.study.sensitivity import run_sensitivity

README = Path(__file__).resolve().parents[2] / "README.md"


def _quoted(name: str) -> str:
    m = re.search(rf"<!-- {name} -->(.*?)<!-- /{name} -->", README.read_text(encoding="utf-8"), re.S)
    assert m, f"README lacks the <!-- {name} --> sentence"
    return " ".join(m.group(1).split())


@pytest.mark.slow
def test_readme_findings_are_the_reports():
    sc = load_scenario(None)
    run = run_study(sc, ["lqr"], t_record=0.0, jobs=2)
    sens = run_sensitivity(None, sc, run.table, jobs=2)
    res = build_results(run, sens)
    assert _quoted("verdicts") == verdict_sentence(res)
    assert _quoted("sensitivity") == sensitivity_sentence(res)
