"""Screenshot a study report in headless Chromium: ``python tools/screenshot_report.py REPORT.html OUT.png``.

Looks at the report the way a reader's browser shows it (fonts, tables, embedded figures).
Needs Chromium (``apt-get install -y chromium``); ``--height`` sets the window height (px).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("report", type=Path)
    ap.add_argument("png", type=Path)
    ap.add_argument("--width", type=int, default=1280)
    ap.add_argument("--height", type=int, default=2000)
    a = ap.parse_args(argv)
    exe = next((shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome") if shutil.which(n)), None)
    if exe is None:
        print("error: chromium: not found (apt-get install -y chromium)", file=sys.stderr)
        return 2
    if not a.report.is_file():
        print(f"error: report: {a.report}: no such file", file=sys.stderr)
        return 2
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--no-first-run", "--hide-scrollbars",
           f"--screenshot={a.png.resolve()}", f"--window-size={a.width},{a.height}", a.report.resolve().as_uri()]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if done.returncode != 0 or not a.png.is_file():
        print(f"error: chromium: exit {done.returncode}: {done.stderr.strip()[-300:]}", file=sys.stderr)
        return 1
    print(f"wrote {a.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
