"""docs/reference/parameters.md is the project's reference notes on the study's lost constants, as they are."""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "reference" / "parameters.md"


@pytest.mark.skipif(not SHARED.exists(), reason="the project's shared reference notes are not beside this clone")
def test_shipped_copy_is_the_shared_notes():
    copy = (ROOT / "docs" / "reference" / "parameters.md").read_text(encoding="utf-8")
    body = copy.split("-->\n\n", 1)[1]  # after the one-line header saying what the copy is
    assert body == SHARED.read_text(encoding="utf-8")
