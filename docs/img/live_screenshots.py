"""Take the live view's screenshots in docs/img (chromium driven by playwright).

python docs/img/live_screenshots.py
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT / "tests" / "live"))

from conftest import CHROMIUM_ARGS  # noqa: E402
from live_process import Live  # noqa: E402
from playwright.sync_api import sync_playwright  # noqa: E402


def shoot(ctx, scenario: str, out: str, setup) -> None:
    live = Live(ROOT / "scenarios" / scenario)
    try:
        page = ctx.new_page()
        page.goto(live.url)
        page.locator("#status").filter(has_text="paused").wait_for()
        setup(live, page)
        time.sleep(1.0)  # the page draws the last update
        page.screenshot(path=str(ROOT / "docs" / "img" / out))
        page.close()
    finally:
        live.stop()


def eight(live, page) -> None:
    live.control("speed", 2.0)
    live.control("play")
    live.wait(lambda s: s["t"] >= 6.0)
    live.control("pause")


def dropout(live, page) -> None:
    page.check("#bp-lost")
    live.wait(lambda s: s["breakpoints"] == ["lost"])
    live.control("speed", 0.0)
    page.click("#play")
    page.locator("#status").filter(has_text="break").wait_for()


def main() -> None:
    with sync_playwright() as pw:
        ctx = pw.chromium.launch_persistent_context(
            tempfile.mkdtemp(prefix="relbeh-shots-"),
            executable_path="/usr/bin/chromium",
            headless=True,
            args=CHROMIUM_ARGS,
            viewport={"width": 1480, "height": 740},
        )
        shoot(ctx, "eight.toml", "live.png", eight)
        shoot(ctx, "pass_dropout.toml", "live_break.png", dropout)
        ctx.close()


if __name__ == "__main__":
    main()
