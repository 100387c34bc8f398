"""Run SPIN on the exported joint model: verdict, shortest trail in ticks, statistics.

Used by the cross-check tests and ``bench/verify.py``; needs ``spin`` and ``gcc`` on
PATH. SPIN runs breadth-first (``-DBFS``) so its trail is a shortest one; the trail is
replayed (``spin -t``) and its ``TICK`` lines counted.
"""

from __future__ import annotations

import re
import resource
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path


@dataclass
class SpinResult:
    violated: bool
    ticks: int | None  # length of the shortest trail, in ticks
    states: int  # stored states without the intermediate atomic ones
    stored: int  # every stored state (SPIN's own count)
    transitions: int
    seconds: float  # pan's search time
    compile_seconds: float
    complete: bool
    #: CPU time (user + system) of pan's whole run: timed like relbeh's search
    cpu_seconds: float = 0.0


def available() -> bool:
    return shutil.which("spin") is not None and shutil.which("gcc") is not None


def _num(pattern: str, text: str, default: float = 0) -> float:
    mm = re.search(pattern, text)
    return float(mm.group(1)) if mm else default


def run_spin(
    model_text: str,
    props: str | tuple[str, ...] | None = None,
    timeout: float = 300.0,
    opt: str = "-O2",
    hash_bits: int = 22,
) -> SpinResult:
    """Verify ``model_text`` (all assertions, or only ``props``) with SPIN's BFS."""
    if isinstance(props, str):
        props = (props,)
    defs = ["-DONLY", *(f"-DCHK_{p}=1" for p in props)] if props else []
    with tempfile.TemporaryDirectory(prefix="relbeh-spin-") as d:
        wd = Path(d)
        (wd / "model.pml").write_text(model_text, encoding="utf-8")
        t0 = time.perf_counter()
        subprocess.run(
            ["spin", *defs, "-a", "model.pml"],
            cwd=wd,
            check=True,
            capture_output=True,
            timeout=timeout,
        )
        subprocess.run(
            ["gcc", opt, "-DBFS", "-DSAFETY", "-DMEMLIM=8000", "-o", "pan", "pan.c"],
            cwd=wd,
            check=True,
            capture_output=True,
            timeout=timeout,
        )
        compile_s = time.perf_counter() - t0
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        out = subprocess.run(
            ["./pan", f"-w{hash_bits}"], cwd=wd, capture_output=True, text=True, timeout=timeout
        ).stdout
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime
        errors = int(_num(r"errors:\s*(\d+)", out))
        stored = int(_num(r"(\d+) states, stored", out))
        nominal = int(_num(r"(\d+) nominal states", out, stored))
        trans = int(_num(r"(\d+) transitions", out))
        secs = _num(r"elapsed time ([\d.e+-]+) seconds", out)
        ticks = None
        if errors:
            rep = subprocess.run(
                ["spin", *defs, "-t", "model.pml"],
                cwd=wd,
                capture_output=True,
                text=True,
                timeout=timeout,
            ).stdout
            ticks = sum(1 for line in rep.splitlines() if line.strip().startswith("TICK"))
        complete = "Search not completed" not in out or errors > 0
        return SpinResult(
            bool(errors), ticks, nominal, stored, trans, secs, compile_s, complete, cpu
        )
