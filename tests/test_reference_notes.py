"""docs/reference/parameters.md is the project's reference notes on the study's lost constants, as they are.

The copy's text is pinned by its SHA-256 (recorded when it was copied, 2026-12-24), so an edit of the copy
fails on every machine, CI's clean clone included; where the shared notes sit beside the repository, they
are compared too, so a change there asks for a new copy (and a new digest).
"""

import hashlib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared" / "reference" / "parameters.md"
COPIED = "958b90f3c7884a49e1c4e7259cbfce92103c455b7341af086961fd7ec7b5f968"


def _body() -> str:
    copy = (ROOT / "docs" / "reference" / "parameters.md").read_text(encoding="utf-8")
    head, sep, body = copy.partition("<!-- the notes -->\n\n")  # after the header saying what the copy is
    assert sep and head.startswith("<!-- A copy of the project's reference notes")
    return body


def test_shipped_copy_is_the_copied_text():
    assert hashlib.sha256(_body().encode()).hexdigest() == COPIED


@pytest.mark.skipif(not SHARED.exists(), reason="the project's shared reference notes are not beside this clone")
def test_shipped_copy_is_the_shared_notes():
    assert _body() == SHARED.read_text(encoding="utf-8")
