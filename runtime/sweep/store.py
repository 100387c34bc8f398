"""The results directory: streamed Parquet parts, a manifest, and the final tables.

Layout of ``DIR``::

    manifest.json        spec, versions, root seed, points, parts, finished trial ids
    parts/part-00001.parquet ...   results as they stream in (each written atomically),
    parts/part-00001.csv ...       each part also as CSV
    results.parquet      every trial, sorted by (point, replicate)  -- on completion
    results.csv          the same as CSV
    .lock                held (POSIX record lock) by the one run writing here

The manifest is the source of truth: a part counts once the manifest names it (the
part is written first, then the manifest, both atomically), so a run killed at any
instant resumes with a consistent set of finished trials; an unlisted part left by a
kill is overwritten. Finished trial ids are stored per point as inclusive replicate
ranges (``{"0": [[0, 499]]}``) to stay small for big sweeps.

Results hold only what the trial decided (coordinates, seed, status, error, params,
metrics), so a resumed run ends with exactly the tables of an uninterrupted one;
wall-clock and CPU times per trial stay in the parts and the manifest's timing summary.

One run at a time: the store takes an exclusive lock on ``DIR/.lock`` (``fcntl.lockf``,
released by the kernel when the holder dies, so a killed run leaves no stale lock; pool
workers forked later do not inherit it). On ``--resume`` the listed parts are read back
and checked against the manifest: a part that is missing, unreadable or of another
schema is dropped and the trials only it held run again; a trial the manifest counts
but no part holds runs again. The manifest also records a SHA-256 of every input file
(scenarios, behaviour sources and their imports); a resume with any of them changed is
refused, naming the files.
"""

from __future__ import annotations

import fcntl
import json
import os
import platform
import re
import sys
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from runtime.sweep.kinds import TrialKind
from runtime.sweep.spec import ExperimentSpec

FORMAT = "relbeh-sweep/1"
MANIFEST = "manifest.json"
PARTS = "parts"
LOCK = ".lock"
_PART_NUMBER = re.compile(r"part-(\d+)\.parquet$")

_ARROW = {"bool": pa.bool_(), "int": pa.int64(), "float": pa.float64(), "str": pa.string()}


class StoreError(Exception):
    """The results directory can't be used as asked (exists, spec differs, corrupt)."""


def _atomic_bytes(path: Path, data: bytes) -> None:
    # runtime/ must not import the CLI; same technique as cli.common.write_atomic
    import tempfile

    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _param_type(values: Iterable[Any]) -> pa.DataType:
    vals = list(values)
    if all(isinstance(v, bool) for v in vals):
        return pa.bool_()
    if all(isinstance(v, int) and not isinstance(v, bool) for v in vals):
        return pa.int64()
    if all(isinstance(v, int | float) and not isinstance(v, bool) for v in vals):
        return pa.float64()
    return pa.string()


def schema_for(kind: TrialKind, points: list[dict[str, Any]]) -> pa.Schema:
    """The fixed column layout of one experiment's results."""
    fields = [
        pa.field("point", pa.int64()),
        pa.field("replicate", pa.int64()),
        pa.field("seed", pa.int64()),
        pa.field("status", pa.string()),
        pa.field("error", pa.string()),
    ]
    names = sorted({k for p in points for k in p})
    for name in names:
        fields.append(pa.field(f"param.{name}", _param_type(p.get(name) for p in points)))
    for name, typ in kind.metrics.items():
        fields.append(pa.field(name, _ARROW[typ]))
    return pa.schema(fields)


def _ranges(values: Iterable[int]) -> list[list[int]]:
    out: list[list[int]] = []
    for v in sorted(set(values)):
        if out and v == out[-1][1] + 1:
            out[-1][1] = v
        else:
            out.append([v, v])
    return out


def _expand(ranges: list[list[int]]) -> set[int]:
    return {v for lo, hi in ranges for v in range(lo, hi + 1)}


def _git() -> dict[str, str]:
    """The source commit (and whether runtime/ or behaviours/ had local edits), if the
    code runs from a git checkout: results depend on the field's code, not just on seeds."""
    import subprocess

    root = Path(__file__).resolve().parents[2]
    if not (root / ".git").exists():
        return {}
    try:
        head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "--short=12", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            [
                "git",
                "-C",
                str(root),
                "status",
                "--porcelain",
                "--",
                "runtime",
                "behaviours",
                "scenarios",
                "experiments",
            ],
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return {}
    return {"git": head + ("+local-edits" if dirty else "")}


def versions() -> dict[str, str]:
    import numpy

    try:
        from importlib.metadata import version

        relbeh = version("relbeh")
    except Exception:
        relbeh = "0.1.0+src"
    return {
        "relbeh": relbeh,
        **_git(),
        "python": sys.version.split()[0],
        "numpy": numpy.__version__,
        "pyarrow": pa.__version__,
        "platform": platform.platform(),
    }


class DirectoryLock:
    """An exclusive lock on ``out/.lock`` for as long as one run writes into ``out``.

    ``fcntl.lockf`` (a POSIX record lock) belongs to this process: the kernel drops it
    when the process ends however it ends (no stale lock after a kill), and processes
    forked later do not hold it. The file keeps the holder's pid for the message.
    """

    def __init__(self, out: Path) -> None:
        out.mkdir(parents=True, exist_ok=True)
        path = out / LOCK
        self._fd: int | None = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            fcntl.lockf(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.pread(self._fd, 64, 0).decode("ascii", "replace").strip()
            os.close(self._fd)
            self._fd = None
            who = f" (pid {holder})" if holder.isdigit() else ""
            raise StoreError(
                f"{out} is in use by another relbeh experiment{who}; wait for it to finish "
                "or choose another --out"
            ) from None
        os.ftruncate(self._fd, 0)
        os.pwrite(self._fd, f"{os.getpid()}\n".encode(), 0)

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)  # closing drops the record lock
            self._fd = None


def _part_number(name: str) -> int:
    m = _PART_NUMBER.search(name)
    return int(m.group(1)) if m else 0


def _held_trials(
    out: Path, parts: list[str], schema: pa.Schema
) -> tuple[list[str], dict[int, set[int]], list[str]]:
    """Read the listed parts back: the usable ones, the trials they hold, and a note for
    every part dropped (missing, unreadable, or not this experiment's columns)."""
    good: list[str] = []
    held: dict[int, set[int]] = {}
    dropped: list[str] = []
    want = {f.name: f.type for f in schema}
    for name in parts:
        path = out / name
        if not isinstance(name, str) or not name.startswith(f"{PARTS}/") or ".." in name:
            dropped.append(f"{name!r}: not a part name")
            continue
        try:
            table = pq.read_table(path)
        except FileNotFoundError:
            dropped.append(f"{name}: missing")
            continue
        except (OSError, pa.ArrowException) as exc:
            dropped.append(f"{name}: unreadable ({type(exc).__name__})")
            continue
        got = {f.name: f.type for f in table.schema}
        wrong = [n for n, t in want.items() if got.get(n) != t]
        if wrong:
            dropped.append(f"{name}: other columns than this experiment's ({', '.join(wrong[:3])})")
            continue
        good.append(name)
        for p, r in zip(
            table.column("point").to_pylist(), table.column("replicate").to_pylist(), strict=True
        ):
            held.setdefault(int(p), set()).add(int(r))
    return good, held, dropped


def _changed_inputs(old: Mapping[str, Any], new: Mapping[str, str]) -> list[str]:
    out = []
    for name in sorted(set(old) | set(new)):
        if name not in new:
            out.append(f"{name} (no longer an input)")
        elif name not in old:
            out.append(f"{name} (a new input)")
        elif old[name] != new[name]:
            out.append(name)
    return out


@dataclass
class StoreStats:
    finished: int
    errors: int


class ResultStore:
    """Streams result rows of one experiment into ``out`` and keeps the manifest."""

    def __init__(
        self,
        out: Path,
        spec: ExperimentSpec,
        kind: TrialKind,
        points: list[dict[str, Any]],
        *,
        resume: bool,
        flush_rows: int = 2000,
        flush_seconds: float = 5.0,
        behaviours: Mapping[str, str] | None = None,
        inputs: Mapping[str, str] | None = None,
    ) -> None:
        self.out = Path(out)
        self.behaviours = dict(behaviours or {})
        #: input file -> sha256 of its content (scenarios, behaviour sources, imports)
        self.inputs = dict(inputs or {})
        #: parts dropped on resume (missing, unreadable, wrong schema), with why
        self.dropped: list[str] = []
        #: trials the manifest counted but no readable part held (run again)
        self.recovered = 0
        self.spec = spec
        self.kind = kind
        self.points = points
        self.schema = schema_for(kind, points)
        self.flush_rows = flush_rows
        self.flush_seconds = flush_seconds
        self._buffer: list[dict[str, Any]] = []
        self._last_flush = time.monotonic()
        self._finished: dict[int, set[int]] = {}
        self._parts: list[str] = []
        self._errors = 0
        self._wall = 0.0
        self._cpu = 0.0
        self._prior_elapsed = 0.0
        self._started = time.monotonic()
        self._manifest: dict[str, Any] = {}
        self._lock = DirectoryLock(self.out)
        try:
            self._open(resume)
        except BaseException:
            self._lock.release()
            raise

    def close(self) -> None:
        """Release the folder (the lock); the store writes nothing more."""
        self._lock.release()

    # ------------------------------------------------------------------ setup
    def _open(self, resume: bool) -> None:
        path = self.out / MANIFEST
        if path.exists():
            if not resume:
                raise StoreError(
                    f"{self.out} already holds results; pass --resume to continue that run "
                    "or choose another --out"
                )
            try:
                old = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:
                raise StoreError(f"{path}: unreadable manifest ({exc})") from None
            if not isinstance(old, dict) or old.get("format") != FORMAT:
                raise StoreError(f"{path}: not a relbeh sweep manifest")
            if old.get("spec_sha256") != self.spec.digest():
                raise StoreError(
                    f"{path}: the experiment differs from the one these results came from "
                    "(spec or --trials changed); use a new --out"
                )
            if old.get("behaviours", {}) != self.behaviours:
                raise StoreError(
                    f"{path}: the compiled behaviours changed since these results were made; "
                    "use a new --out"
                )
            changed = _changed_inputs(old.get("inputs", {}), self.inputs)
            if changed:
                raise StoreError(
                    f"{path}: input files changed since these results were made: "
                    f"{', '.join(changed)}; use a new --out (or restore them)"
                )
            try:
                listed = {int(p): _expand(r) for p, r in old.get("finished", {}).items()}
                parts = [str(x) for x in old.get("parts", [])]
                timing = old.get("timing", {})
                self._wall = float(timing.get("trial_wall_s", 0.0))
                self._cpu = float(timing.get("trial_cpu_s", 0.0))
                self._prior_elapsed = float(timing.get("elapsed_s", 0.0))
            except (AttributeError, TypeError, ValueError) as exc:
                raise StoreError(f"{path}: damaged manifest ({exc})") from None
            self._manifest = old
            self._manifest["spec"] = self.spec.canonical()  # presentation may have changed
            # trust only what the parts hold: a part lost, damaged or overwritten
            # (another run, a disk fault) gives its trials back to the plan
            self._parts, held, self.dropped = _held_trials(self.out, parts, self.schema)
            self._finished = {}
            for point, reps in held.items():
                both = reps & listed.get(point, set())
                if both:
                    self._finished[point] = both
            self.recovered = sum(len(v) for v in listed.values()) - sum(
                len(v) for v in self._finished.values()
            )
            self._errors = self._count_errors()
        else:
            self.out.mkdir(parents=True, exist_ok=True)
            self._manifest = {
                "format": FORMAT,
                "spec": self.spec.canonical(),
                "spec_sha256": self.spec.digest(),
                "root_seed": self.spec.seed,
                "kind": self.kind.name,
                "trials_per_point": self.spec.trials,
                "points": self.points,
                "behaviours": self.behaviours,  # alias -> sha256 of the IR JSON
                "inputs": self.inputs,  # input file -> sha256 of its content
                "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            }
        self._manifest["versions"] = versions()
        self._write_manifest("running")

    def _count_errors(self) -> int:
        """Error rows among the finished trials, read from the kept parts."""
        if not self._parts:
            return 0
        table = read_parts(self.out, self._parts, self.schema)
        n = 0
        for p, r, st in zip(
            table.column("point").to_pylist(),
            table.column("replicate").to_pylist(),
            table.column("status").to_pylist(),
            strict=True,
        ):
            n += st != "ok" and r in self._finished.get(p, ())
        return n

    def is_finished(self, point: int, replicate: int) -> bool:
        return replicate in self._finished.get(point, ())

    @property
    def stats(self) -> StoreStats:
        return StoreStats(sum(len(v) for v in self._finished.values()), self._errors)

    # ------------------------------------------------------------------ streaming
    def add(self, rows: Iterable[dict[str, Any]]) -> None:
        self._buffer.extend(rows)
        if (
            len(self._buffer) >= self.flush_rows
            or time.monotonic() - self._last_flush >= self.flush_seconds
        ):
            self.flush()

    def _table(self, rows: list[dict[str, Any]]) -> pa.Table:
        # column by column: this runs in the main process while the workers wait for
        # it to take their next batches, so it must stay small next to a trial
        points = [self.points[row["point"]] for row in rows]
        cols: dict[str, list[Any]] = {}
        for f in self.schema:
            name = f.name
            if name.startswith("param."):
                key = name[6:]
                cols[name] = [params.get(key) for params in points]
            else:
                cols[name] = [row.get(name) for row in rows]
        cols["wall_s"] = [row.get("wall_s") for row in rows]
        cols["cpu_s"] = [row.get("cpu_s") for row in rows]
        schema = self.schema.append(pa.field("wall_s", pa.float64()))
        schema = schema.append(pa.field("cpu_s", pa.float64()))
        return pa.table(cols, schema=schema)

    def flush(self) -> None:
        """Write buffered rows as one Parquet part, then record it in the manifest."""
        self._last_flush = time.monotonic()
        if not self._buffer:
            return
        rows, self._buffer = self._buffer, []
        name = f"{PARTS}/part-{self._next_part():05d}.parquet"
        table = self._table(rows)
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink)
        _atomic_bytes(self.out / name, sink.getvalue().to_pybytes())
        csv_sink = pa.BufferOutputStream()  # the same part as CSV, for eyes and spreadsheets
        pacsv.write_csv(table, csv_sink)
        _atomic_bytes(self.out / name.replace(".parquet", ".csv"), csv_sink.getvalue().to_pybytes())
        self._parts.append(name)
        for row in rows:
            self._finished.setdefault(int(row["point"]), set()).add(int(row["replicate"]))
            self._errors += row["status"] != "ok"
            self._wall += float(row.get("wall_s") or 0.0)
            self._cpu += float(row.get("cpu_s") or 0.0)
        self._write_manifest("running")

    def _next_part(self) -> int:
        """A number above every part listed or on disk: a dropped part's file is never
        reused, and a listed part is never overwritten."""
        on_disk = [_part_number(p.name) for p in (self.out / PARTS).glob("part-*.parquet")]
        return max([0, *on_disk, *(_part_number(p) for p in self._parts)]) + 1

    def _write_manifest(self, status: str, extra: Mapping[str, Any] | None = None) -> None:
        m = self._manifest
        m["status"] = status
        m["parts"] = self._parts
        m["finished"] = {str(p): _ranges(r) for p, r in sorted(self._finished.items())}
        m["finished_count"] = sum(len(v) for v in self._finished.values())
        m["errors"] = self._errors
        m["timing"] = {
            "elapsed_s": round(self._prior_elapsed + time.monotonic() - self._started, 3),
            "trial_wall_s": round(self._wall, 3),
            "trial_cpu_s": round(self._cpu, 3),
        }
        m["updated"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        if extra:
            m.update(extra)
        _atomic_bytes(self.out / MANIFEST, (json.dumps(m, indent=1) + "\n").encode())

    # ------------------------------------------------------------------ finishing
    def finish(self, run_info: Mapping[str, Any] | None = None) -> pa.Table:
        """Flush, then write ``results.parquet`` and ``results.csv`` (sorted)."""
        self.flush()
        table = read_parts(self.out, self._parts, self.schema)
        expected = len(self.points) * self.spec.trials
        status = "complete" if table.num_rows == expected else "partial"
        self._errors = int(sum(1 for st in table.column("status").to_pylist() if st != "ok"))
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink)
        _atomic_bytes(self.out / "results.parquet", sink.getvalue().to_pybytes())
        csv_sink = pa.BufferOutputStream()
        pacsv.write_csv(table, csv_sink)
        _atomic_bytes(self.out / "results.csv", csv_sink.getvalue().to_pybytes())
        self._write_manifest(status, {"last_run": dict(run_info or {})})
        return table


def read_parts(out: Path, parts: list[str], schema: pa.Schema | None = None) -> pa.Table:
    """Every listed part, deduplicated by (point, replicate), sorted, without timings.
    Raises :class:`StoreError` naming a part that cannot be read."""
    tables = []
    for p in parts:
        try:
            tables.append(pq.read_table(Path(out) / p))
        except (OSError, pa.ArrowException) as exc:
            raise StoreError(f"{Path(out) / p}: unreadable results part ({exc})") from None
    if not tables:
        if schema is None:
            raise StoreError(f"{out}: no results yet")
        return schema.empty_table()
    try:
        table = pa.concat_tables(tables, promote_options="permissive")
    except pa.ArrowException as exc:
        raise StoreError(f"{out}: results parts of different shapes ({exc})") from None
    timings = [c for c in ("wall_s", "cpu_s") if c in table.column_names]
    if timings:
        table = table.drop_columns(timings)
    table = table.sort_by([("point", "ascending"), ("replicate", "ascending")])
    # a part rewritten after a kill may repeat trials: keep the first of each id
    pts = table.column("point").to_pylist()
    reps = table.column("replicate").to_pylist()
    keep = [i for i in range(len(pts)) if i == 0 or (pts[i], reps[i]) != (pts[i - 1], reps[i - 1])]
    if len(keep) != table.num_rows:
        table = table.take(pa.array(keep))
    if schema is not None:
        try:
            table = table.select(schema.names).cast(schema)
        except (KeyError, pa.ArrowException) as exc:
            raise StoreError(
                f"{out}: results parts lack this experiment's columns ({exc})"
            ) from None
    return table


def load_results(out: Path) -> tuple[dict[str, Any], pa.Table]:
    """The manifest and the result table of a results directory (no rerun)."""
    out = Path(out)
    path = out / MANIFEST
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise StoreError(f"{out}: no {MANIFEST} (not a results directory)") from None
    except (OSError, ValueError) as exc:
        raise StoreError(f"{path}: unreadable manifest ({exc})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise StoreError(f"{path}: not a relbeh sweep manifest")
    final = out / "results.parquet"
    if final.exists() and manifest.get("status") in ("complete", "partial"):
        try:
            return manifest, pq.read_table(final)
        except (OSError, pa.ArrowException) as exc:
            raise StoreError(f"{final}: unreadable ({exc})") from None
    parts = manifest.get("parts", [])
    if not isinstance(parts, list):
        raise StoreError(f"{path}: damaged manifest (parts is not a list)")
    return manifest, read_parts(out, [str(p) for p in parts])
