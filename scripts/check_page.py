"""Open a page in headless Chromium, as a user's browser would, and check that it loads and
that every image on it decodes; optionally save a screenshot.

    python scripts/check_page.py runs/demo/index.html [--screenshot runs/demo/page.png]

The page reports itself: once loaded it writes ``N/M`` (images decoded / images) into its
body's ``data-images`` attribute (``scripts/demo.py`` writes that script into the page), and
Chromium's ``--dump-dom`` prints the DOM after the load. Chromium comes from Debian's
packages (``apt-get install chromium``). Exit status: 0 all images load, 1 not, 2 no browser.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path


def browser() -> str | None:
    return next((b for b in ("chromium", "chromium-browser", "google-chrome")
                 if shutil.which(b)), None)


def run(exe: str, url: str, *flags: str) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory() as profile:
        return subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu",
                               "--allow-file-access-from-files", f"--user-data-dir={profile}",
                               "--virtual-time-budget=10000", *flags, url],
                              capture_output=True, text=True, timeout=120)


def check(page: Path, screenshot: Path | None = None) -> tuple[int, int]:
    """(images decoded, images) on the page as Chromium loaded it."""
    exe = browser()
    if exe is None:
        raise FileNotFoundError("no Chromium found: apt-get install chromium")
    url = page.resolve().as_uri()
    proc = run(exe, url, "--dump-dom")
    m = re.search(r'data-images="(\d+)/(\d+)"', proc.stdout)
    if not m:
        raise RuntimeError(f"{page}: the page did not report its images (not a demo page, or "
                           f"it did not load): {proc.stderr[-500:]}")
    if screenshot:
        run(exe, url, f"--screenshot={screenshot.resolve()}", "--window-size=1200,3000")
    return int(m.group(1)), int(m.group(2))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python scripts/check_page.py", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("page")
    ap.add_argument("--screenshot", default=None)
    args = ap.parse_args(argv)
    page = Path(args.page)
    if not page.is_file():
        print(f"error: {page}: no such page", file=sys.stderr)
        return 2
    try:
        ok, total = check(page, Path(args.screenshot) if args.screenshot else None)
    except FileNotFoundError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except RuntimeError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    print(f"{page}: loaded in Chromium, {ok} of {total} images decode")
    return 0 if ok == total and total > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
