"""The results directory: streamed Parquet parts, a manifest, and the final tables.

Layout of ``DIR``::

    manifest.json        spec, versions, root seed, points, parts, finished trial ids
    parts/part-00001.parquet ...   results as they stream in (each written atomically),
    parts/part-00001.csv ...       each part also as CSV
    results.parquet      every trial, sorted by (point, replicate)  -- on completion
    results.csv          the same as CSV

The manifest is the source of truth: a part counts once the manifest names it (the
part is written first, then the manifest, both atomically), so a run killed at any
instant resumes with a consistent set of finished trials; an unlisted part left by a
kill is overwritten. Finished trial ids are stored per point as inclusive replicate
ranges (``{"0": [[0, 499]]}``) to stay small for big sweeps.

Results hold only what the trial decided (coordinates, seed, status, error, params,
metrics), so a resumed run ends with exactly the tables of an uninterrupted one;
wall-clock and CPU times per trial stay in the parts and the manifest's timing summary.
"""

from __future__ import annotations

import json
import platform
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

_ARROW = {"bool": pa.bool_(), "int": pa.int64(), "float": pa.float64(), "str": pa.string()}


class StoreError(Exception):
    """The results directory can't be used as asked (exists, spec differs, corrupt)."""


def _atomic_bytes(path: Path, data: bytes) -> None:
    # runtime/ must not import the CLI; same technique as cli.common.write_atomic
    import os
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
    ) -> None:
        self.out = Path(out)
        self.behaviours = dict(behaviours or {})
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
        self._open(resume)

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
            if old.get("format") != FORMAT:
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
            self._manifest = old
            self._manifest["spec"] = self.spec.canonical()  # presentation may have changed
            self._parts = list(old.get("parts", []))
            self._finished = {int(p): _expand(r) for p, r in old.get("finished", {}).items()}
            self._errors = int(old.get("errors", 0))
            self._wall = float(old.get("timing", {}).get("trial_wall_s", 0.0))
            self._cpu = float(old.get("timing", {}).get("trial_cpu_s", 0.0))
            self._prior_elapsed = float(old.get("timing", {}).get("elapsed_s", 0.0))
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
                "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            }
        self._manifest["versions"] = versions()
        self._write_manifest("running")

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
        name = f"{PARTS}/part-{len(self._parts) + 1:05d}.parquet"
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
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink)
        _atomic_bytes(self.out / "results.parquet", sink.getvalue().to_pybytes())
        csv_sink = pa.BufferOutputStream()
        pacsv.write_csv(table, csv_sink)
        _atomic_bytes(self.out / "results.csv", csv_sink.getvalue().to_pybytes())
        self._write_manifest(status, {"last_run": dict(run_info or {})})
        return table


def read_parts(out: Path, parts: list[str], schema: pa.Schema | None = None) -> pa.Table:
    """Every listed part, deduplicated by (point, replicate), sorted, without timings."""
    tables = [pq.read_table(Path(out) / p) for p in parts]
    if not tables:
        if schema is None:
            raise StoreError(f"{out}: no results yet")
        return schema.empty_table()
    table = pa.concat_tables(tables, promote_options="permissive")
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
        table = table.select(schema.names).cast(schema)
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
    if manifest.get("format") != FORMAT:
        raise StoreError(f"{path}: not a relbeh sweep manifest")
    final = out / "results.parquet"
    if final.exists() and manifest.get("status") in ("complete", "partial"):
        return manifest, pq.read_table(final)
    return manifest, read_parts(out, manifest.get("parts", []))
