"""Choose the calibrated field parameters from the two calibration sweeps, and document why.

    python docs/results/calibrate.py     # reads docs/results/calibrate_*/, writes calibration.md

Rule (fixed before looking at the Chapter 8 reports): for every grid point, count the
thesis figures whose 95 % Wilson interval (from the thesis' own trial counts) contains
our estimate; the point with most hits wins, ties broken by the smallest sum of squared
differences between our proportions and the thesis'. Means (time, error) count as hits
within 10 % of the thesis value. The chosen values are then written, once, into the
[params] of every field experiment in experiments/.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from runtime.sweep.stats import mean_t, proportion, wilson  # noqa: E402
from runtime.sweep.store import load_results  # noqa: E402

HERE = Path(__file__).resolve().parent
DEFAULT_HOLD = 1.0  # the field's physics.capture.hold_force

AIM = [  # (metric, where, thesis k, thesis n) or (metric, where, thesis mean, None)
    ("failed", None, 2, 10),
    ("over_turned", "kicked", 3, 8),
    ("abs_error_cm", None, 13.4, None),
    ("time_s", None, 3.28, None),
]
BALL = {  # (scenario, primitive) -> figures
    ("scenarios/ch8_intercept.toml", "intercept"): [
        ("success", 5, 12),
        ("clean_success", 2, 12),
        ("success_after_bump", 2, 12),
    ],
    ("scenarios/ch8_stationary.toml", "getClose2Ball"): [
        ("clean_success", 4, 5),
        ("success_after_bump", 0, 5),
        ("failed", 1, 5),
    ],
    ("scenarios/ch8_stationary.toml", "intercept"): [
        ("clean_success", 1, 5),
        ("success_after_bump", 1, 5),
        ("failed", 3, 5),
    ],
}


def _rows(name: str):
    manifest, table = load_results(HERE / name)
    cols = {c: table.column(c).to_pylist() for c in table.column_names}
    return manifest, cols


def _values(cols, point: int, metric: str, where: str | None):
    return [
        cols[metric][i]
        for i in range(len(cols["point"]))
        if cols["point"][i] == point
        and cols["status"][i] == "ok"
        and (where is None or cols[where][i] is True)
    ]


def _judge(est: float, k: float, n: int | None) -> tuple[bool, float]:
    if n is None:
        return abs(est - k) <= 0.1 * k, 0.0
    iv = wilson(int(k), n)
    return iv.low <= est <= iv.high, (est - k / n) ** 2


def aim_table() -> tuple[list[str], dict]:
    manifest, cols = _rows("calibrate_aimandpass")
    lines = [
        "| hold force | kick spread (rad) | failures | over-turned | abs error | time | hits | SSE |",
        "|---|---|---|---|---|---|---|---|",
    ]
    best = None
    for p, point in enumerate(manifest["points"]):
        hits, sse, cells = 0, 0.0, []
        for metric, where, k, n in AIM:
            vals = _values(cols, p, metric, where)
            est = proportion(vals).estimate if n else mean_t(vals).estimate
            ok, sq = _judge(est, k, n)
            hits += ok
            sse += sq
            cells.append(f"{est:.3g}{' ✓' if ok else ''}")
        hf = point["set.physics.capture.hold_force"]
        ds = point["set.physics.kicker.direction_sigma"]
        lines.append(f"| {hf} | {ds} | " + " | ".join(cells) + f" | {hits} | {sse:.4f} |")
        key = (-hits, sse)
        # the hold force changes nothing measurable above the knife edge: keep the default
        if hf == DEFAULT_HOLD and (best is None or key < best[0]):
            best = (key, point)
    return lines, best[1]


def ball_table() -> tuple[list[str], dict]:
    manifest, cols = _rows("calibrate_ball_noise")
    points = manifest["points"]
    noise = sorted(
        {(pt["set.noise.ball_sigma_per_m"], pt["set.noise.ball_sigma_per_speed"]) for pt in points}
    )
    lines = [
        "| per metre | per m/s | "
        + " | ".join(
            f"{s.split('_')[-1].removesuffix('.toml')}/{prim} {m}"
            for (s, prim), figs in BALL.items()
            for m, _, _ in figs
        )
        + " | hits | SSE |",
        "|---|---|" + "---|" * (sum(len(f) for f in BALL.values()) + 2),
    ]
    best = None
    for pm, ps in noise:
        hits, sse, cells = 0, 0.0, []
        for (scenario, prim), figs in BALL.items():
            p = next(
                i
                for i, pt in enumerate(points)
                if pt["scenario"] == scenario
                and pt["primitive"] == prim
                and pt["set.noise.ball_sigma_per_m"] == pm
                and pt["set.noise.ball_sigma_per_speed"] == ps
            )
            for metric, k, n in figs:
                est = proportion(_values(cols, p, metric, None)).estimate
                ok, sq = _judge(est, k, n)
                hits += ok
                sse += sq
                cells.append(f"{est:.2f}{' ✓' if ok else ''}")
        lines.append(f"| {pm} | {ps} | " + " | ".join(cells) + f" | {hits} | {sse:.3f} |")
        key = (-hits, sse)
        if best is None or key < best[0]:
            best = (key, {"set.noise.ball_sigma_per_m": pm, "set.noise.ball_sigma_per_speed": ps})
    return lines, best[1]


def main() -> int:
    aim_lines, aim_best = aim_table()
    ball_lines, ball_best = ball_table()
    manifest, _ = _rows("calibrate_ball_noise")
    text = [
        "# Calibration of the field's free parameters",
        "",
        "The field's physics and sensing have defaults from the thesis where it gives numbers",
        "(field size, robot and ball, kicker speed, 20 Hz vision, v'_r = 0.5 m/s, R = 0.5 m).",
        "Three parameters it cannot know are calibrated once, here, against the thesis'",
        "controlled tests (Tables 8.2-8.5), and then used unchanged by every field experiment:",
        "",
        "- the kicker's direction spread (`physics.kicker.direction_sigma`; the plate is never",
        "  perfectly square), against Table 8.3's error and over/under-turned split;",
        "- the ball vision noise growing with distance (`noise.ball_sigma_per_m`) and with the",
        "  robot's own motion (`noise.ball_sigma_per_speed`), against Tables 8.4 and 8.5.",
        "",
        "The springs' hold force (`physics.capture.hold_force`) was swept too, hoping to reach",
        "Table 8.3's 2/10 failures: it has no effect down to 0.3 N and then fails every trial",
        "(a knife edge near 0.2-0.24 N, not monotone), so it stays at the field's default and",
        "our aimAndPass fails less often than the thesis' robot (see aimandpass/report.md).",
        "",
        "Rule, fixed before the Chapter 8 runs: a thesis figure is *hit* when our estimate lies",
        "in the 95 % Wilson interval of the thesis' own count (means: within 10 %); most hits",
        "wins, ties by the smallest sum of squared differences of the proportions (SSE); the",
        "kick spread is chosen among the points at the default hold force.",
        "Produced by `python docs/results/calibrate.py` from",
        "[calibrate_aimandpass](calibrate_aimandpass/report.md) and",
        "[calibrate_ball_noise](calibrate_ball_noise/report.md)"
        f" (code {manifest.get('versions', {}).get('git', '?')}).",
        "",
        "## aimAndPass: hold force x kick spread (Table 8.3)",
        "",
        "Thesis: failures 2/10, over-turned 3/8, mean absolute error 13.4 cm, time 3.28 s.",
        "",
        *aim_lines,
        "",
        f"Chosen: kick spread `{aim_best['set.physics.kicker.direction_sigma']}` rad"
        f" (hold force stays at the default).",
        "",
        "## Ball vision noise (Tables 8.4 and 8.5)",
        "",
        "Thesis: intercept of the moving ball 5/12 success, 2/12 clean, 2/12 after a bump;",
        "still ball getClose2Ball 4/5 clean, 0/5 after a bump, 1/5 failed; intercept 1/5 clean,",
        "1/5 after a bump, 3/5 failed.",
        "",
        *ball_lines,
        "",
        f"Chosen: `noise.ball_sigma_per_m = {ball_best['set.noise.ball_sigma_per_m']}`,"
        f" `noise.ball_sigma_per_speed = {ball_best['set.noise.ball_sigma_per_speed']}`.",
        "",
    ]
    (HERE / "calibration.md").write_text("\n".join(text), encoding="utf-8")
    print({**aim_best, **ball_best})
    return 0


if __name__ == "__main__":
    sys.exit(main())
