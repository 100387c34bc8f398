"""Golden outputs of the field, to prove that an optimisation changed nothing simulated.

    python bench/identity.py record DIR [--root TREE] [--trials N]
    python bench/identity.py check DIR [--trials N]
    python bench/identity.py compare [--base REV] [--trials N]

``record`` writes, for the source tree ``TREE`` (default: this one), one text file per
output into ``DIR``:

* ``scenario/<name>.trace.jsonl``: ``relbeh run scenarios/<name>.toml --trace`` (the CLI
  in a fresh interpreter, the bytes of the trace file) and ``<name>.stdout.json`` (its
  ``--output-format json`` summary, without the file names);
* ``scenario/<name>.record.txt``: the same run with ``record=True``, every robot's path,
  every observed ball sample and every intercept point at full float precision (so a
  change in the physics' last bit shows, not only one in what the summary rounds);
* ``experiment/<name>.rows.jsonl`` and ``<name>.report.md``: every experiment in
  ``experiments/*.toml`` with ``--trials`` (default 3) trials per point on the serial
  executor (timing columns dropped), and its report. ``full_pass`` runs once more on a
  two-worker pool (``<name>.pool.rows.jsonl``), which must give the same rows.

``--what scenarios`` (or ``experiments``) records and compares only that part.
``check DIR`` records this tree into a temporary directory and compares it with
``DIR`` file by file (exit 1 and the first differing line of each file on a
difference). ``compare --base REV`` does both in one go: it extracts ``REV`` (default
``main``) with ``git archive`` into a temporary directory, records it and this tree,
and compares. Each tree is recorded in its own interpreter.
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
#: columns of a result row that measure the machine, not the simulation
TIMING = ("wall_s", "cpu_s")
#: the report's lines naming the wall time of the last run and the source's commit
_LAST_RUN = re.compile(r"^(- Last run: .* in )[0-9.]+ s$", re.MULTILINE)
_COMMIT = re.compile(r"^(- Versions: .*?)git [0-9a-f]+(\+local-edits)?, ", re.MULTILINE)


def _cli(root: Path, args: list[str]) -> subprocess.CompletedProcess:
    """``relbeh ARGS`` of the tree ``root`` in a fresh interpreter."""
    code = f"import sys; sys.path.insert(0, {str(root)!r}); from relbeh_cli import main; main()"
    return subprocess.run(
        [sys.executable, "-c", code, *args],
        cwd=root,
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "PYTHONHASHSEED": "0"},
    )


def _record_scenarios(root: Path, out: Path) -> None:
    from relbeh_cli.cmd_run import prepare_any
    from runtime.field.kind import standard_registry
    from runtime.field.run import run_scenario

    out.mkdir(parents=True, exist_ok=True)
    for path in sorted((root / "scenarios").glob("*.toml")):
        name = path.stem
        trace = out / f"{name}.trace.jsonl"
        res = _cli(root, ["run", str(path), "--trace", str(trace), "--output-format", "json"])
        if res.returncode != 0:
            raise SystemExit(f"relbeh run {path} failed ({res.returncode}): {res.stderr}")
        summary = json.loads(res.stdout)
        summary.pop("files", None)
        (out / f"{name}.stdout.json").write_text(json.dumps(summary, indent=1) + "\n")
        registry = standard_registry()
        kind, sc, modules, _ = prepare_any(path, registry=registry)
        if kind.name != "field":  # another world: its result (the trace has the rest)
            rec = kind.run(sc, None, modules=modules, registry=registry)
            line = f"result {json.dumps(rec.to_json(), sort_keys=True)}"
            (out / f"{name}.record.txt").write_text(line + "\n")
            continue
        rec = run_scenario(sc, None, modules=modules, record=True)
        w = rec.world
        lines = [f"result {json.dumps(rec.to_json(), sort_keys=True)}"]
        for rid, path_ in w.paths.items():
            lines += [f"path {rid} {p!r}" for p in path_]
        for rid, s in w.sensors.items():
            lines += [f"observed {rid} {o!r}" for o in s.observed or ()]
        lines += [f"intercept {p!r}" for p in w.intercepts]
        lines += [f"frame {json.dumps(f)}" for f in rec.frames]
        (out / f"{name}.record.txt").write_text("\n".join(lines) + "\n")


def _rows(table) -> str:
    cols = [c for c in table.column_names if c not in TIMING]
    data = {c: table.column(c).to_pylist() for c in cols}
    rows = [{c: data[c][i] for c in cols} for i in range(table.num_rows)]
    rows.sort(key=lambda r: (r["point"], r["replicate"]))
    return "".join(json.dumps(r, sort_keys=True, default=repr) + "\n" for r in rows)


def _record_experiments(root: Path, out: Path, trials: int) -> None:
    from relbeh_cli.cmd_experiment import compile_behaviours
    from runtime.sweep.executors import PoolExecutor, SerialExecutor
    from runtime.sweep.report import build_report
    from runtime.sweep.runner import run_experiment
    from runtime.sweep.spec import load_spec

    takes = inspect.signature(run_experiment).parameters
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="relbeh-identity-") as tmp:
        for path in sorted((root / "experiments").glob("*.toml")):
            spec = load_spec(path).with_trials(trials)
            # file parameters resolve next to the experiment file (where a tree knows it)
            where = {"base_dir": path.parent} if "base_dir" in takes else {}
            modules = compile_behaviours(spec, path)
            target = Path(tmp) / spec.name
            result = run_experiment(spec, target, pool=SerialExecutor(), modules=modules, **where)
            (out / f"{spec.name}.rows.jsonl").write_text(_rows(result.table))
            report = build_report(target).markdown
            (out / f"{spec.name}.report.md").write_text(
                _COMMIT.sub(r"\1", _LAST_RUN.sub(r"\1<seconds>", report))
            )
            if spec.name == "full_pass":
                pool = PoolExecutor(2)
                try:
                    pooled = run_experiment(
                        spec, target / "pool", pool=pool, modules=modules, **where
                    )
                finally:
                    pool.close()
                (out / f"{spec.name}.pool.rows.jsonl").write_text(_rows(pooled.table))


def record(root: Path, out: Path, trials: int, what: str = "all") -> None:
    """Record the golden outputs of the tree ``root`` into ``out`` (in a subprocess, so
    that the tree's own modules are the ones imported); ``what``: ``all``,
    ``scenarios`` or ``experiments``."""
    code = (
        f"import sys; sys.path.insert(0, {str(root)!r}); sys.path.insert(0, {str(HERE / 'bench')!r}); "
        f"import identity; from pathlib import Path; "
    )
    if what in ("all", "scenarios"):
        code += (
            f"identity._record_scenarios(Path({str(root)!r}), Path({str(out)!r}) / 'scenario'); "
        )
    if what in ("all", "experiments"):
        code += f"identity._record_experiments(Path({str(root)!r}), Path({str(out)!r}) / 'experiment', {trials})"
    res = subprocess.run(
        [sys.executable, "-c", code], cwd=root, env={**os.environ, "PYTHONHASHSEED": "0"}
    )
    if res.returncode != 0:
        raise SystemExit(f"recording {root} failed ({res.returncode})")


def compare(a: Path, b: Path, what: str = "all") -> int:
    """Compare two recordings file by file; print each difference; the number of them."""
    if what != "all":  # only the part recorded
        sub = what[:-1]
        a, b = a / sub, b / sub
    names = sorted(
        {p.relative_to(a) for p in a.rglob("*") if p.is_file()}
        | {p.relative_to(b) for p in b.rglob("*") if p.is_file()}
    )
    bad = 0
    for name in names:
        pa, pb = a / name, b / name
        if not pa.exists() or not pb.exists():
            print(f"only in {'the base' if pa.exists() else 'this tree'}: {name}")
            bad += 1
            continue
        la, lb = pa.read_text().splitlines(), pb.read_text().splitlines()
        if la == lb:
            continue
        bad += 1
        i = next(
            (i for i, (x, y) in enumerate(zip(la, lb, strict=False)) if x != y),
            min(len(la), len(lb)),
        )
        print(f"DIFFERS {name} at line {i + 1} ({len(la)} vs {len(lb)} lines)")
        print(f"  base: {la[i][:300] if i < len(la) else '<end>'}")
        print(f"  here: {lb[i][:300] if i < len(lb) else '<end>'}")
    print(f"{len(names)} files compared, {bad} differ")
    return bad


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record")
    r.add_argument("dir", type=Path)
    r.add_argument("--root", type=Path, default=HERE)
    c = sub.add_parser("check")
    c.add_argument("dir", type=Path)
    b = sub.add_parser("compare")
    b.add_argument("--base", default="main")
    for p in (r, c, b):
        p.add_argument("--trials", type=int, default=3)
        p.add_argument("--what", choices=("all", "scenarios", "experiments"), default="all")
    args = ap.parse_args(argv)
    if args.cmd == "record":
        record(args.root.resolve(), args.dir.resolve(), args.trials, args.what)
        return 0
    with tempfile.TemporaryDirectory(prefix="relbeh-identity-") as tmp:
        here = Path(tmp) / "here"
        if args.cmd == "check":
            record(HERE, here, args.trials, args.what)
            return 1 if compare(args.dir.resolve(), here, args.what) else 0
        base_tree, base = Path(tmp) / "tree", Path(tmp) / "base"
        base_tree.mkdir()
        archive = subprocess.run(
            ["git", "archive", args.base], cwd=HERE, capture_output=True, check=True
        ).stdout
        subprocess.run(["tar", "-x", "-C", str(base_tree)], input=archive, check=True)
        record(base_tree, base, args.trials, args.what)
        record(HERE, here, args.trials, args.what)
        return 1 if compare(base, here) else 0


if __name__ == "__main__":
    raise SystemExit(main())
