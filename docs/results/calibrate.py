"""Check the field's calibration against the thesis' controlled tests, and document it.

    python docs/results/calibrate.py     # reads docs/results/calibrate_*/, writes calibration.md

The field's defaults were calibrated once by the field (docs/field.md, 30 trials per
set-up). The two calibration sweeps here re-run them with 300 trials per grid point
and judge them by :data:`RULE` (written down before that run): the report says where
the field's defaults stand, which point the rule picks, and whether the defaults stand.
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

#: The rule, written down (and committed, issue 16) before the 300-seed run it judges.
RULE = """\
## The rule (written down before the 300-seed run)

This rule was committed before the runs below were made (issue 16; the earlier check
of this page had 100-200 trials per point and no rule in the history before it).

1. **Set-ups**: Table 8.3 (aimAndPass, `scenarios/ch8_aimandpass.toml`), Table 8.4
   (intercept of the 1.2 m/s ball passing diagonally in front,
   `scenarios/ch8_intercept.toml`) and Table 8.5 (the still ball 2.25 m behind,
   `scenarios/ch8_stationary.toml`, with getClose2Ball and with intercept).
2. **Grids** (as the earlier check): springs' slip per radian {0, 0.05, 0.1, 0.15} x
   kick direction spread {0, 0.02 rad}; ball vision noise per metre {0.015, 0.025,
   0.05} x per m/s of own speed {0.04, 0.1, 0.2}. **300 trials per point**, root seeds
   8901 and 8902, every other parameter at the field's default.
3. **Score of a point**: a thesis figure is *hit* (✓) when our estimate lies in the
   95 % Wilson interval of the thesis' own count (a mean: within 10 % of the thesis'
   mean); a point's score is its number of hits, ties broken by the smaller sum of
   squared differences of the proportions (SSE).
4. **Decision**: the best point replaces the field's defaults only if it hits at least
   **two** more figures than the defaults do (with 5-12 thesis trials per figure, one
   hit more or less is within the thesis' own sampling error). Otherwise the defaults
   stand. Either way the outcome is stated below and nothing is tuned afterwards; a
   change of defaults means every report is rerun.
"""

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
                if Path(pt["scenario"]).name == Path(scenario).name  # the file, not its spelling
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
    verdict = (
        f" By rule 4 the defaults stand ({bh - dh} hit(s) more, fewer than two)."
        if bh - dh < 2
        else f" By rule 4 the defaults are replaced by the best point ({bh - dh} hits more)."
    )
    return (
        f"The field's defaults hit {dh} figures (SSE {ds:.3f}); the best point {bh} (SSE {bs:.3f})."
        + verdict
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
        "distance and with the robot's own motion and turn rate. The two sweeps below re-check",
        "them with 300 trials per grid point by the rule that follows, so that the thesis'",
        "small samples (5-12 trials) are compared with estimates whose own error is small.",
        "",
        RULE,
        "(The reports are stricter for means: where Table 8.2 lists the values they use the",
        "thesis' own t interval.) Produced by `python docs/results/calibrate.py` from",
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
