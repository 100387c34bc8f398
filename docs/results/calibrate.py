"""Check the field's calibration against the thesis' controlled tests, and document it.

    python docs/results/calibrate.py     # reads docs/results/calibrate_*/, writes calibration.md

The field's defaults were calibrated once by the field (docs/field.md, 30 trials per
set-up). The two calibration-check sweeps here re-run them with 100-200 trials per
grid point. Rule (fixed before looking at the Chapter 8 reports): a thesis figure is
hit when our estimate lies in the 95 % Wilson interval of the thesis' own count (means:
within 10 %); per grid point we count hits and the sum of squared differences of the
proportions (SSE). The report says where the field's defaults stand and which point
the rule would pick; nothing is written back: the experiments use the field defaults.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from runtime.sweep.stats import mean_t, proportion, wilson  # noqa: E402
from runtime.sweep.store import load_results  # noqa: E402

HERE = Path(__file__).resolve().parent
SCORES: dict[str, tuple[int, float]] = {}

#: the field's defaults (runtime/field/config.py) for the swept parameters
DEFAULTS = {
    "set.physics.capture.slip_per_radian": 0.1,
    "set.physics.kicker.direction_sigma": 0.0,
    "set.noise.ball_sigma_per_m": 0.025,
    "set.noise.ball_sigma_per_speed": 0.1,
}

AIM = [  # (metric, where, thesis k, thesis n) or (metric, where, thesis mean, None)
    ("failed", None, 2, 10),
    ("over_turned", "kicked", 3, 8),
    ("abs_error_cm", None, 13.4, None),
    ("time_s", None, 3.28, None),
]
BALL = {  # (scenario, primitive) -> figures
    ("../scenarios/ch8_intercept.toml", "intercept"): [
        ("success", 5, 12),
        ("clean_success", 2, 12),
        ("success_after_bump", 2, 12),
    ],
    ("../scenarios/ch8_stationary.toml", "getClose2Ball"): [
        ("clean_success", 4, 5),
        ("success_after_bump", 0, 5),
        ("failed", 1, 5),
    ],
    ("../scenarios/ch8_stationary.toml", "intercept"): [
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
        "| slip per radian | kick spread (rad) | failures | over-turned | abs error | time | hits | SSE |",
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
        sl = point["set.physics.capture.slip_per_radian"]
        ds = point["set.physics.kicker.direction_sigma"]
        mark = " (field default)" if _is_default(point) else ""
        lines.append(f"| {sl}{mark} | {ds} | " + " | ".join(cells) + f" | {hits} | {sse:.4f} |")
        key = (-hits, sse)
        if _is_default(point):
            SCORES["aim_default"] = (hits, sse)
        if best is None or key < best[0]:
            best = (key, point)
            SCORES["aim_best"] = (hits, sse)
    return lines, best[1]


def _is_default(point: dict) -> bool:
    return all(point.get(k, v) == v for k, v in DEFAULTS.items())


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
        mark = (
            " (field default)"
            if _is_default({"set.noise.ball_sigma_per_m": pm, "set.noise.ball_sigma_per_speed": ps})
            else ""
        )
        lines.append(f"| {pm}{mark} | {ps} | " + " | ".join(cells) + f" | {hits} | {sse:.3f} |")
        key = (-hits, sse)
        if mark:
            SCORES["ball_default"] = (hits, sse)
        if best is None or key < best[0]:
            best = (key, {"set.noise.ball_sigma_per_m": pm, "set.noise.ball_sigma_per_speed": ps})
            SCORES["ball_best"] = (hits, sse)
    return lines, best[1]


def _margin(which: str) -> str:
    dh, ds = SCORES[f"{which}_default"]
    bh, bs = SCORES[f"{which}_best"]
    return (
        f"The field's defaults hit {dh} figures (SSE {ds:.3f}); the best point {bh} (SSE {bs:.3f})."
        + (
            " The defaults stand: as many hits, and 5-12 thesis trials cannot tell the SSEs apart."
            if dh >= bh
            else " A recalibration would gain hits."
        )
    )


def main() -> int:
    aim_lines, aim_best = aim_table()
    ball_lines, ball_best = ball_table()
    manifest, _ = _rows("calibrate_ball_noise")
    text = [
        "# Calibration of the field, checked",
        "",
        "The field's physics and sensing take the thesis' numbers where it gives them (field",
        "size, robot and ball, one kick speed, 20 Hz vision, v'_r = 0.5 m/s, R = 0.5 m). What it",
        "cannot know was calibrated once, by the field, against the controlled tests of",
        'Chapter 8 with 30 trials per set-up (docs/field.md, "Calibration against Chapter 8"):',
        "the springs' slip per radian turned with the ball, the ball vision noise growing with",
        "distance and with the robot's own motion and turn rate. Every experiment here uses",
        "those defaults unchanged. The two sweeps below re-check them with 100-200 trials per",
        "grid point, so that the thesis' small samples (5-12 trials) are compared with",
        "estimates whose own error is small.",
        "",
        "Rule, fixed before the Chapter 8 runs: a thesis figure is *hit* (✓) when our estimate",
        "lies in the 95 % Wilson interval of the thesis' own count (means: within 10 %); per",
        "point, hits and the sum of squared differences of the proportions (SSE). (The",
        "reports are stricter for means: where Table 8.2 lists the values they use the thesis'",
        "own t interval, e.g. [3.20, 3.36] s for the time, which 3.39 s misses.) Produced by",
        "`python docs/results/calibrate.py` from",
        "[calibrate_aimandpass](calibrate_aimandpass/report.md) and",
        "[calibrate_ball_noise](calibrate_ball_noise/report.md)"
        f" (code {manifest.get('versions', {}).get('git', '?')}).",
        "",
        "## aimAndPass: spring slip x kick spread (Table 8.3)",
        "",
        "Thesis: failures 2/10, over-turned 3/8, mean absolute error 13.4 cm, time 3.28 s.",
        "",
        *aim_lines,
        "",
        "Best point by the rule: slip"
        f" {aim_best['set.physics.capture.slip_per_radian']}, kick spread"
        f" {aim_best['set.physics.kicker.direction_sigma']} rad"
        + (" (the field's defaults)." if _is_default(aim_best) else " (not the field's defaults)."),
        _margin("aim"),
        "",
        "## Ball vision noise (Tables 8.4 and 8.5)",
        "",
        "Thesis: intercept of the moving ball 5/12 success, 2/12 clean, 2/12 after a bump;",
        "still ball getClose2Ball 4/5 clean, 0/5 after a bump, 1/5 failed; intercept 1/5 clean,",
        "1/5 after a bump, 3/5 failed.",
        "",
        *ball_lines,
        "",
        f"Best point by the rule: `noise.ball_sigma_per_m = {ball_best['set.noise.ball_sigma_per_m']}`,"
        f" `noise.ball_sigma_per_speed = {ball_best['set.noise.ball_sigma_per_speed']}`"
        + (
            " (the field's defaults)." if _is_default(ball_best) else " (not the field's defaults)."
        ),
        _margin("ball"),
        "",
    ]
    (HERE / "calibration.md").write_text("\n".join(text), encoding="utf-8")
    print({**aim_best, **ball_best})
    return 0


if __name__ == "__main__":
    sys.exit(main())
