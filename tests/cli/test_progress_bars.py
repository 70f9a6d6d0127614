"""The progress bars fit the terminal: the label gives way, never the counts or the times."""

import io
import re

import pytest
import rich.console

import flexdamp.cli.progress as progress


@pytest.mark.parametrize("width", [80, 100, 140])
def test_two_bars_with_long_labels_keep_their_times_whole(monkeypatch, width):
    buf = io.StringIO()
    real = rich.console.Console

    def console(*args, **kwargs):  # the bars' console, recorded at a fixed width as a terminal
        kwargs.pop("stderr", None)
        return real(file=buf, width=width, force_terminal=True, color_system=None)

    monkeypatch.setattr(rich.console, "Console", console)
    monkeypatch.setattr(progress, "on_terminal", lambda: True)
    with progress.progress_bars() as bars:
        cases, sens = bars.task("cases"), bars.task("sensitivity")
        for i in range(1, 49):
            cases("planar_truss_proof_mass energy_lqr mode2 (time series for the figures)", i, 48)
            sens("link inertias x2: planar truss proof mass, from all modes", 100 + i, 1140)
    lines = [ln for ln in re.split(r"[\r\n]", re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", buf.getvalue())) if "━" in ln]
    assert lines and max(len(ln) for ln in lines) <= width
    for ln in lines:  # name, bar, count, elapsed, remaining, label
        times = re.findall(r"\d+:\d\d:\d\d|-:--:--", ln)
        assert len(times) == 2, ln
