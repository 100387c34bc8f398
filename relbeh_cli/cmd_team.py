"""``relbeh team SCENARIO --transport zenoh``: one process per robot, plus the world.

Starts ``relbeh robot`` once per robot of the scenario (each its own process, its own
Zenoh peer connecting to this one), waits until every robot is set up, gives them all
one epoch (tick 0 of the team's clock), and serves the world (the field, scripted, a plug-in's)
from this process on the same tick grid. When every robot has stopped (or the duration
and a grace period have passed) it stops the stragglers (SIGTERM, then SIGKILL), so no
process outlives the team, and merges the robots' traces into one (``--trace``).

The team key comes from ``--key-file`` or ``RELBEH_TEAM_KEY``; without either a fresh
random key is written to a private temporary file for this run. Exit 0 when the team
ran; 2 for a scenario, key or transport problem.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import secrets
import selectors
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Annotated, Any

import typer

from relbeh_cli.common import EXIT_OK, OutputFormat, emit_json, output_problem, usage_error

READY_TIMEOUT = 60.0  # s for every robot process to start, compile and connect
SETTLE = 0.5  # s between "all ready" and tick 0 (Zenoh peers find each other)


def team(
    scenario: Annotated[Path, typer.Argument(help="Scenario file (TOML).", show_default=False)],
    transport: Annotated[
        str,
        typer.Option(
            "--transport",
            help="zenoh (one process per robot) or sim (the simulated radio, one process).",
        ),
    ] = "zenoh",
    trace: Annotated[Path | None, typer.Option("--trace", help="The merged trace.")] = None,
    mcap: Annotated[
        Path | None,
        typer.Option("--mcap", help="An MCAP log (states, radio, blackboards, scene)."),
    ] = None,
    key_file: Annotated[
        Path | None, typer.Option("--key-file", help="Team key file (else RELBEH_TEAM_KEY).")
    ] = None,
    set_: Annotated[
        list[str] | None, typer.Option("--set", help="Override a scenario key: KEY=VALUE.")
    ] = None,
    seed: Annotated[int | None, typer.Option("--seed", min=0, help="The world's seed.")] = None,
    output_format: Annotated[
        OutputFormat, typer.Option("--output-format", help="text or json.")
    ] = OutputFormat.text,
) -> None:
    """Run a scenario's robots as deployed (one process each over Zenoh, or on the
    simulated radio in one process) and merge their traces."""
    for out in (trace, mcap):
        problem = None if out is None else output_problem(out, [scenario])
        if problem is not None:
            raise typer.Exit(usage_error(problem, output_format))
    args = (scenario, trace, mcap, key_file, tuple(set_ or ()), seed, output_format)
    if transport == "zenoh":
        raise typer.Exit(_team(*args))
    if transport == "sim":
        raise typer.Exit(_team_sim(*args))
    raise typer.Exit(
        usage_error(
            f"--transport {transport[:40]!r}: not a transport (zenoh or sim)", output_format
        )
    )


class WorldStop:
    """The stop rule's world events (``Team.world_stops``, e.g. the field's
    ``captured``): true once ``after`` seconds of team time have passed since the first
    of them happened in the world process (the robots are then stopped with SIGTERM)."""

    def __init__(self, world: Any, kinds: tuple[str, ...], after: float) -> None:
        self.world, self.kinds, self.after = world, frozenset(kinds), float(after)
        self.at: float | None = None
        self.reason: str | None = None

    def __call__(self, now: float) -> bool:
        if self.at is None and self.kinds:
            for e in getattr(self.world, "events", ()):
                if e.kind in self.kinds:
                    self.at, self.reason = float(e.t), e.kind
                    break
        return self.at is not None and now >= self.at + self.after - 1e-9


def _p99_ms(xs: list[float]) -> float | None:
    if not xs:
        return None
    s = sorted(xs)
    return round(1e3 * s[min(len(s) - 1, int(0.99 * len(s)))], 3)


def _json_safe(v: Any) -> Any:
    return json.loads(json.dumps(v, default=str)) if v is not None else None


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Robots:
    """The robot processes of a team: started, made ready, stopped, reaped."""

    def __init__(self, argv_of: dict[str, list[str]], env: dict[str, str]) -> None:
        self.procs: dict[str, subprocess.Popen] = {}
        for rid, argv in argv_of.items():
            self.procs[rid] = subprocess.Popen(
                argv,
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
                env=env,
            )

    def wait_ready(self, timeout: float) -> list[str]:
        """Robots that did not say ``ready`` in time (empty: all did)."""
        sel = selectors.DefaultSelector()
        for rid, p in self.procs.items():
            assert p.stdout is not None  # started with stdout=PIPE
            sel.register(p.stdout, selectors.EVENT_READ, rid)
        waiting = set(self.procs)
        end = time.monotonic() + timeout
        while waiting and time.monotonic() < end:
            for key, _ in sel.select(timeout=0.2):
                line = key.fileobj.readline()  # type: ignore[union-attr]  # a pipe
                if line.strip() == "ready" or not line:
                    waiting.discard(key.data)
                    sel.unregister(key.fileobj)
            if any(self.procs[r].poll() is not None for r in waiting):
                break
        sel.close()
        return sorted(r for r in self.procs if r in waiting or self.procs[r].poll() is not None)

    def start(self, epoch: float) -> None:
        for p in self.procs.values():
            assert p.stdin is not None  # started with stdin=PIPE
            with contextlib.suppress(BrokenPipeError, OSError):
                p.stdin.write(f"{epoch!r}\n")
                p.stdin.flush()

    def alive(self) -> bool:
        return any(p.poll() is None for p in self.procs.values())

    def stop(self, grace: float = 2.0) -> None:
        """SIGTERM the living, SIGKILL whoever is left after ``grace``, reap all."""
        for p in self.procs.values():
            if p.poll() is None:
                p.terminate()
        end = time.monotonic() + grace
        for p in self.procs.values():
            with contextlib.suppress(subprocess.TimeoutExpired):
                p.wait(timeout=max(0.0, end - time.monotonic()))
        for p in self.procs.values():
            if p.poll() is None:
                p.kill()
                p.wait()

    def reports(self) -> dict[str, Any]:
        out = {}
        for rid, p in self.procs.items():
            text = p.stdout.read() if p.stdout else ""
            err = p.stderr.read() if p.stderr else ""
            rep: Any = None
            for line in reversed(text.splitlines()):
                with contextlib.suppress(ValueError):
                    rep = json.loads(line)
                    break
            out[rid] = {"exit": p.returncode, "report": rep, "stderr": err[-2000:]}
        return out


def _team(
    path: Path,
    trace: Path | None,
    mcap: Path | None,
    key_file: Path | None,
    overrides: tuple[str, ...],
    seed: int | None,
    fmt: OutputFormat,
) -> int:
    from relbeh_cli.deploy import TeamError, load_team
    from runtime.deploy.node import WORLD, WorldServer
    from runtime.deploy.transport import ZenohTransport
    from runtime.deploy.wire import Codec, Verifier, read_key
    from runtime.scenario import ScenarioError

    try:
        tm = load_team(path, overrides)
    except ScenarioError as exc:
        return usage_error("; ".join(exc.lines()), fmt)
    except (TeamError, OSError) as exc:
        return usage_error(str(exc), fmt)
    work = Path(tempfile.mkdtemp(prefix="relbeh-team-"))
    env = dict(os.environ)
    try:
        if key_file is None and not env.get("RELBEH_TEAM_KEY"):
            key_file = work / "team.key"
            fd = os.open(key_file, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
            with os.fdopen(fd, "w") as fh:
                fh.write(secrets.token_hex(32))
        key = read_key(str(key_file) if key_file else None, env)
    except (ValueError, OSError) as exc:
        return usage_error(str(exc), fmt)
    sc = tm.scenario
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    try:
        net = ZenohTransport(tm.name, WORLD, [endpoint], [], clock=time.time)
    except Exception as exc:
        return usage_error(f"cannot open the Zenoh session on {endpoint}: {exc}", fmt)
    ids = [r.id for r in sc.robots]
    traces = {r: work / f"{r}.jsonl" for r in ids}
    base = [sys.executable, "-m", "relbeh_cli", "robot", str(path)]
    set_args = [a for o in overrides for a in ("--set", o)]
    key_args = ["--key-file", str(key_file)] if key_file else []
    argv = {
        r: [
            *base,
            "--id",
            r,
            "--connect",
            endpoint,
            *key_args,
            "--trace",
            str(traces[r]),
            *set_args,
        ]
        for r in ids
    }
    robots = Robots(argv, env)
    t_start = time.time()
    log = None
    try:
        late = robots.wait_ready(READY_TIMEOUT)
        if late:
            robots.stop()
            errs = {r: v["stderr"].strip().splitlines()[-1:] for r, v in robots.reports().items()}
            return usage_error(f"robot processes not ready: {', '.join(late)} {errs}", fmt)
        epoch = time.time() + SETTLE
        world = tm.world_server_parts(sc.seed if seed is None else seed)
        server = WorldServer(
            world,
            net,
            Codec(tm.name, key, int(time.time() * 1000)),
            Verifier(tm.name, key, frozenset(ids)),
            tm.period,
            epoch,
            heuristics=tm.heuristics,
            natives=tm.natives,
            lead=tm.period / 2,
        )
        try:
            log = _open_log(mcap, tm, "zenoh", traces, server)
        except OSError as exc:
            return usage_error(f"cannot write the MCAP log {mcap}: {exc.strerror}", fmt)
        sys.stderr.write(
            "".join(f"relbeh team: robot {r} pid {p.pid}\n" for r, p in robots.procs.items())
        )
        sys.stderr.flush()
        robots.start(epoch)
        kills = dict(tm.kills)
        killed: dict[str, float] = {}
        watch = WorldStop(world, tm.world_stops, sc.stop.after)

        def running() -> bool:
            now = time.time() - epoch
            for r, at in list(kills.items()):
                if now >= at:
                    robots.procs[r].kill()  # kill -9: the robot gets no say
                    killed[r] = round(now, 4)
                    del kills[r]
            return robots.alive() and not watch(server.k * tm.period)

        server.run(sc.duration + 1.0, running=running)
    except BaseException:
        if log is not None:
            log.abort()
        raise
    finally:
        robots.stop()
        net.close()
    reports = robots.reports()
    robot_rows = {
        r: {"pid": robots.procs[r].pid, "exit": v["exit"], **(v["report"] or {})}
        for r, v in reports.items()
    }
    extra = {"killed": killed, "epoch": epoch}
    return _finish(
        tm, "zenoh", traces, trace, log, work, robot_rows, server, watch, extra, t_start, fmt
    )


def _trace_meta(tm: Any, transport: str, traces: dict[str, Path]) -> dict[str, Any]:
    """The merged trace's header meta (and the MCAP log's)."""
    ids = list(tm.specs)
    return {
        "scenario": tm.scenario.name,
        "world": tm.kind.name,
        "transport": transport,
        "robots": ids,
        "period": tm.period,
        "merged_from": [traces[r].name for r in ids],
    }


def _open_log(
    mcap: Path | None, tm: Any, transport: str, traces: dict[str, Path], server: Any
) -> Any:
    if mcap is None:
        return None
    from relbeh_cli.mcaplog.team import TeamLog

    return TeamLog(mcap, _trace_meta(tm, transport, traces), tm, server)


def _finish(
    tm: Any,
    transport: str,
    traces: dict[str, Path],
    trace: Path | None,
    log: Any,
    work: Path,
    robot_rows: dict[str, dict[str, Any]],
    server: Any,
    watch: WorldStop,
    extra: dict[str, Any],
    t_start: float,
    fmt: OutputFormat,
) -> int:
    """Merge the robots' traces, sum the run up, print it (either transport)."""
    from runtime.deploy.merge import merge_traces
    from runtime.running import commitment_summary

    sc, ids, world = tm.scenario, list(tm.specs), server.world
    out = trace or work / "team.jsonl"
    meta = _trace_meta(tm, transport, traces)
    del meta["merged_from"]  # merge_traces adds it
    records = merge_traces([traces[r] for r in ids], ids, tm.period, out, meta)
    shutil.rmtree(work, ignore_errors=True)
    if log is not None:
        log.finish(records)
    ends = [e._asdict() for rec in records for row in rec.robots for e in row.ended]
    result = {
        "ok": True,
        "scenario": sc.name,
        "transport": transport,
        "wall_s": round(time.time() - t_start, 3),
        "ticks": len(records),
        "commitments": commitment_summary(ends),
        "robots": robot_rows,
        "stopped_by": watch.reason,
        "world_ticks": {
            "ticks": server.k,
            "skipped": server.times.skipped,
            "lateness_ms_p99": _p99_ms(server.times.lateness),
            "bad_commands": server.bad_commands,
        },
        "world": _json_safe(world.outcome()) if hasattr(world, "outcome") else None,
        **extra,
        "trace": str(out) if trace else None,
        "mcap": str(log.log_path) if log is not None else None,
    }
    if fmt is OutputFormat.json:
        emit_json(result)
        return EXIT_OK
    how = "robot processes over zenoh" if transport == "zenoh" else "robots on the simulated radio"
    lines = [f"team {sc.name}: {len(ids)} {how}, {len(records)} ticks"]
    for c in result["commitments"]:
        lines.append(f"commitment {c['commitment']} [{c['instance']}]: {c['outcome']}")
        for rid, r in c["robots"].items():
            lines.append(f"  {rid:<12} {r['role']:<10} {r['outcome']:<7} {r['reason']}")
    for rid, r in robot_rows.items():
        lat = r.get("lateness_ms", {})
        lines.append(
            f"  {rid:<12} exit {r['exit']}  ticks {r.get('ticks', '?')}"
            f"  lateness p99 {lat.get('p99', float('nan')):.1f} ms"
            f"  dropped {sum((r.get('dropped') or {}).values())}"
        )
    if trace:
        lines.append(f"wrote trace: {trace}")
    if log is not None:
        lines.append(f"wrote MCAP log: {log.log_path}")
    sys.stdout.write("\n".join(lines) + "\n")
    return EXIT_OK


def _team_sim(
    path: Path,
    trace: Path | None,
    mcap: Path | None,
    key_file: Path | None,
    overrides: tuple[str, ...],
    seed: int | None,
    fmt: OutputFormat,
) -> int:
    """The team on the simulated radio in this process, on simulated time
    (runtime/deploy/lockstep.py): the deployment's code, reproducibly."""
    import numpy as np

    from relbeh_cli.deploy import RobotStop, TeamError, load_team, node_report
    from runtime.deploy.lockstep import Lockstep, RadioHub, RadioTransport
    from runtime.deploy.wire import read_key
    from runtime.scenario import ScenarioError
    from runtime.trace import TraceWriter

    try:
        tm = load_team(path, overrides, processes=False)
        env = dict(os.environ)
        given = key_file is not None or env.get("RELBEH_TEAM_KEY")
        key = read_key(str(key_file) if key_file else None, env) if given else bytes(32)
    except ScenarioError as exc:
        return usage_error("; ".join(exc.lines()), fmt)
    except (TeamError, ValueError, OSError) as exc:
        return usage_error(str(exc), fmt)
    sc = tm.scenario
    seed = sc.seed if seed is None else seed
    t_start = time.time()
    radio_seed = np.random.SeedSequence([seed, 14]).spawn(1)[0]
    hub = RadioHub(tm.radio, tm.specs, np.random.default_rng(radio_seed))
    world = tm.world_server_parts(seed)
    team_ = Lockstep(tm, world, lambda n: RadioTransport(hub, n), key, hub=hub)
    work = Path(tempfile.mkdtemp(prefix="relbeh-team-"))
    traces = {r: work / f"{r}.jsonl" for r in team_.nodes}
    files = {r: open(traces[r], "w", encoding="utf-8") for r in traces}  # noqa: SIM115
    writers = {r: TraceWriter(files[r], {"robot": r, "scenario": sc.name}) for r in traces}
    stops = {r: RobotStop(sc) for r in traces}
    watch = WorldStop(world, tm.world_stops, sc.stop.after)
    try:
        log = _open_log(mcap, tm, "sim", traces, team_.server)
    except OSError as exc:
        for fh in files.values():
            fh.close()
        shutil.rmtree(work, ignore_errors=True)
        return usage_error(f"cannot write the MCAP log {mcap}: {exc.strerror}", fmt)
    cpu0 = time.process_time()
    try:
        end_k = math.ceil(sc.duration / tm.period - 1e-9)
        while team_.k < end_k and len(team_.stopped) < len(traces):
            for r, rec in team_.tick().items():
                if rec is not None:
                    writers[r].write(rec)
                    if stops[r](rec):
                        team_.stopped.add(r)
            if watch(team_.k * tm.period):
                break
    except BaseException:
        if log is not None:
            log.abort()
        raise
    finally:
        for fh in files.values():
            fh.close()
    cpu = (time.process_time() - cpu0) / max(1, len(traces))
    robot_rows = {r: {"exit": 0, **node_report(n, cpu)} for r, n in team_.nodes.items()}
    extra = {"radio": hub.radio.stats(team_.k * tm.period), "seed": seed}
    return _finish(tm, "sim", traces, trace, log, work, robot_rows, team_.server, watch, extra,
                   t_start, fmt)  # fmt: skip


def register(app: typer.Typer) -> None:
    app.command("team")(team)
