"""Notebook reprs: short summaries, never a matrix dump."""

from flexdamp.simulate import simulate
from support import study_proof_masses


def test_reprs_are_short_summaries():
    plant, design, x0 = study_proof_masses()
    res = simulate(plant, design, x0, t_max=0.5)
    for obj, word in ((plant, "first locked modes"), (design, "Riccati residual"), (res, "J_D")):
        text, html = repr(obj), obj._repr_html_()
        assert len(text) < 200 and "\n" not in text and "array" not in text
        assert word in html and len(html) < 3000 and "[[" not in html
    assert "0.7917" in plant._repr_html_()  # the first frequency (Hz)
