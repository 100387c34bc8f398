"""Benchmark: the live view of an eight-robot run (issue 15 §5).

    python bench/live_view.py [--repeat N] [--seconds S]

Runs ``scenarios/eight.toml`` for S simulated seconds (stop rule off) as fast as it
goes, interleaved, best of N: bare (no observer) and live (the live view's server with
a real chromium page connected and drawing). Prints the wall time of each run, the
simulation's slow-down under the live view (target <= 5 %) and the frames the page drew
per second (target 30). The simulation runs in a thread of this process, as in
``relbeh run --live``; the browser (playwright driving Debian's chromium) in its own.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from conftest import CHROMIUM_ARGS  # noqa: E402

from relbeh_cli.cmd_run import prepare  # noqa: E402
from relbeh_cli.live.server import serving  # noqa: E402
from relbeh_cli.live.session import LiveSession  # noqa: E402
from relbeh_cli.render.html import field_meta  # noqa: E402
from runtime.engine import RuleBook  # noqa: E402
from runtime.field.run import build_world, frame_of, run_scenario  # noqa: E402


def main() -> None:
    from playwright.sync_api import sync_playwright

    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=600.0)
    args = ap.parse_args()
    sc, modules, _ = prepare(ROOT / "scenarios" / "eight.toml", ("stop.on=[]",))
    book = RuleBook()
    meta = {**field_meta(build_world(sc, 0)), "title": "eight (benchmark)"}

    def bare() -> float:
        t0 = time.perf_counter()
        run_scenario(sc, modules=modules, until=args.seconds, rulebook=book)
        return time.perf_counter() - t0

    run_scenario(sc, modules=modules, until=5, rulebook=book)  # warm up
    best = {"bare": float("inf"), "live": float("inf")}
    fps: list[float] = []
    with sync_playwright() as pw:
        ctx = pw.chromium.launch_persistent_context(
            tempfile.mkdtemp(prefix="relbeh-bench-chromium-"),
            executable_path="/usr/bin/chromium",
            headless=True,
            args=CHROMIUM_ARGS,
            viewport={"width": 1500, "height": 900},
        )
        for _ in range(args.repeat):
            best["bare"] = min(best["bare"], bare())
            session = LiveSession(meta, frame_of, paused=True, speed=0.0)
            with serving(session, "127.0.0.1", 0) as server:
                page = ctx.new_page()
                page.goto(server.url)
                page.locator("#status").filter(has_text="paused").wait_for()
                wall: list[float] = []

                def go(session=session, wall=wall) -> None:
                    t0 = time.perf_counter()
                    run_scenario(
                        sc,
                        modules=modules,
                        until=args.seconds,
                        rulebook=book,
                        observer=session.observe,
                    )
                    wall.append(time.perf_counter() - t0)
                    session.finish("done")

                thread = threading.Thread(target=go)
                draws0 = page.evaluate("window.relbehLive.draws")
                session.control("play")
                thread.start()
                while thread.is_alive():
                    page.wait_for_timeout(50)
                draws = page.evaluate("window.relbehLive.draws") - draws0
                page.close()
            best["live"] = min(best["live"], wall[0])
            fps.append(draws / wall[0])
        ctx.close()
    slow = 100 * (best["live"] / best["bare"] - 1)
    print(f"bare  {best['bare']:.2f} s wall for {args.seconds:g} simulated s")
    print(
        f"live  {best['live']:.2f} s wall, page drew {max(fps):.1f} frames/s (runs: {', '.join(f'{f:.1f}' for f in fps)})"
    )
    print(f"slow-down under the live view: {slow:+.1f} %  (target <= 5 %); frames/s target 30")


if __name__ == "__main__":
    main()
