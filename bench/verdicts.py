"""The verdict table of ``relbeh check`` on every shipped behaviour and seeded bug.

For each file and each configuration: every property's verdict and, for a violation,
the length in ticks of its shortest counterexample. Run it before and after a change of
the verifier; the two tables must agree on verdicts and lengths (state counts may
shrink). Usage::

    python bench/verdicts.py [--json OUT] [--compare BEFORE.json]

``--compare`` exits 1 when a verdict or length differs from the saved table; it checks
only the rows the saved table has (a file or configuration new since is not run: save
a new table with ``--json`` to include it).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from relbeh_dsl.compiler import compile_file  # noqa: E402
from relbeh_dsl.verify import CheckOptions, check_commitment  # noqa: E402

#: three robots or more: attack3 (a role set of two) and the trio fixtures, at L = 0
MANY = {"attack3.rb"}
TWO = sorted(
    p
    for p in [*(ROOT / "behaviours").glob("*.rb"), *(ROOT / "tests/verify/bugs").glob("*.rb")]
    if p.name not in MANY
)
THREE = [
    ROOT / "tests/runtime/trio.rb",
    *sorted((ROOT / "tests/verify/trio").glob("*.rb")),
    ROOT / "behaviours/attack3.rb",
]
CONFIGS_TWO = {
    "L0": CheckOptions(loss=0),
    "L1": CheckOptions(loss=1),
    "L2": CheckOptions(loss=2),
    "L1 crash": CheckOptions(loss=1, crash=True),
    "L1 dup": CheckOptions(loss=1, dup=True, reorder=True),
}
CONFIGS_THREE = {
    "L0": CheckOptions(loss=0),
    "L0 crash": CheckOptions(loss=0, crash=True),
    "L0 dup": CheckOptions(loss=0, dup=True),
}


def cell(p) -> str:
    if p.status == "violated":
        return f"V{p.length}"
    return {"proved": "ok", "unknown": "?", "not applicable": "n/a"}[p.status]


def table(only: set | None = None) -> list[dict]:
    """Every row, or with ``only`` the rows whose (file, commitment, config) it has."""
    rows = []
    for files, configs in ((TWO, CONFIGS_TWO), (THREE, CONFIGS_THREE)):
        for f in files:
            res = compile_file(f)
            if not res.ok:
                continue
            for c in res.module.commitments:
                for name, opts in configs.items():
                    if only is not None and (str(f.relative_to(ROOT)), c.name, name) not in only:
                        continue
                    t0 = time.perf_counter()
                    r = check_commitment(c, opts, vocabulary=res.module.vocabulary)
                    rows.append(
                        row := {
                            "file": str(f.relative_to(ROOT)),
                            "commitment": c.name,
                            "config": name,
                            "states": r.states,
                            "seconds": round(time.perf_counter() - t0, 2),
                            "verdicts": {p.name: cell(p) for p in r.properties},
                        }
                    )
                    print(_line(row), flush=True)
    return rows


def _line(r: dict) -> str:
    v = " ".join(f"{k[:5]}={x}" for k, x in r["verdicts"].items())
    return f"{r['file']:42} {r['commitment']:22} {r['config']:9} {r['states']:>8} {v}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write the table here")
    ap.add_argument("--compare", help="a saved table: exit 1 on any verdict difference")
    args = ap.parse_args()
    before = (
        {
            (r["file"], r["commitment"], r["config"]): r
            for r in json.loads(Path(args.compare).read_text())
        }
        if args.compare
        else {}
    )
    rows = table(set(before) if args.compare else None)
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n")
    if args.compare:
        bad = 0
        for r in rows:
            b = before.get((r["file"], r["commitment"], r["config"]))
            # a property new since the saved table has no before: compare the rest
            old = {k: v for k, v in r["verdicts"].items() if b is None or k in b["verdicts"]}
            if b is None or b["verdicts"] != old:
                bad += 1
                print(f"DIFF {r['file']} {r['config']}: {b and b['verdicts']} -> {r['verdicts']}")
        gone = set(before) - {(r["file"], r["commitment"], r["config"]) for r in rows}
        for key in sorted(gone):
            bad += 1
            print(f"MISSING {' '.join(key)}: in the saved table, not checked now")
        print(f"{len(rows)} of {len(before)} rows checked, {bad} differ")
        return 1 if bad else 0
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
