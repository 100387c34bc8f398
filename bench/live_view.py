"""Benchmark: the live view of an eight-robot run (issue 15 §5).

    python bench/live_view.py [--repeat N] [--seconds S]

Runs ``scenarios/eight.toml`` for S simulated seconds (stop rule off) as fast as it
goes, interleaved, best of N: bare (no observer) and live (the live view's server with
a real chromium page connected and drawing). Prints the wall time of each run and the
CPU time of the simulation's thread, the simulation's slow-down under the live view in
both (target <= 5 %) and the frames the page drew per second (target 30). The
simulation runs in a thread of this process, as in ``relbeh run --live`` (bare too, for
the same conditions); the browser (playwright driving Debian's chromium) in its own
processes. The thread's CPU time is what the simulation itself pays for being watched
(the session's bookkeeping every tick, a frame when the page asked for one); the wall
time adds what it waits for: the GIL (the server's threads), and a core, on a machine
where the browser's drawing and everything else compete for the same cores.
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

    def timed(observer=None) -> tuple[float, float]:
        """(wall, CPU of its own thread) of one run in a thread of its own."""
        out: list[tuple[float, float]] = []

        def go() -> None:
            t0, c0 = time.perf_counter(), time.thread_time()
            run_scenario(sc, modules=modules, until=args.seconds, rulebook=book, observer=observer)
            out.append((time.perf_counter() - t0, time.thread_time() - c0))

        thread = threading.Thread(target=go)
        thread.start()
        thread.join()
        return out[0]

    run_scenario(sc, modules=modules, until=5, rulebook=book)  # warm up
    best = {"bare": float("inf"), "live": float("inf")}
    cpu = {"bare": float("inf"), "live": float("inf")}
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
            wall_s, cpu_s = timed()
            best["bare"], cpu["bare"] = min(best["bare"], wall_s), min(cpu["bare"], cpu_s)
            session = LiveSession(meta, frame_of, paused=True, speed=0.0)
            with serving(session, "127.0.0.1", 0) as server:
                page = ctx.new_page()
                page.goto(server.url)
                page.locator("#status").filter(has_text="paused").wait_for()
                wall: list[tuple[float, float]] = []

                def go(session=session, wall=wall) -> None:
                    t0, c0 = time.perf_counter(), time.thread_time()
                    run_scenario(
                        sc,
                        modules=modules,
                        until=args.seconds,
                        rulebook=book,
                        observer=session.observe,
                    )
                    wall.append((time.perf_counter() - t0, time.thread_time() - c0))
                    session.finish("done")

                thread = threading.Thread(target=go)
                draws0 = page.evaluate("window.relbehLive.draws")
                session.control("play")
                thread.start()
                # not page.wait_for_timeout in a loop: playwright's client would then run
                # in this process beside the simulation, taking the GIL from it, which
                # `relbeh run --live` (the browser elsewhere) does not have
                thread.join()
                draws = page.evaluate("window.relbehLive.draws") - draws0
                page.close()
            best["live"], cpu["live"] = min(best["live"], wall[0][0]), min(cpu["live"], wall[0][1])
            fps.append(draws / wall[0][0])
        ctx.close()
    slow = 100 * (best["live"] / best["bare"] - 1)
    slow_cpu = 100 * (cpu["live"] / cpu["bare"] - 1)
    print(
        f"bare  {best['bare']:.2f} s wall, {cpu['bare']:.2f} s CPU (its thread) "
        f"for {args.seconds:g} simulated s"
    )
    print(
        f"live  {best['live']:.2f} s wall, {cpu['live']:.2f} s CPU, page drew "
        f"{max(fps):.1f} frames/s (runs: {', '.join(f'{f:.1f}' for f in fps)})"
    )
    print(
        f"slow-down under the live view: {slow:+.1f} % wall, {slow_cpu:+.1f} % CPU of the "
        "simulation's thread  (target <= 5 %); frames/s target 30"
    )


if __name__ == "__main__":
    main()
