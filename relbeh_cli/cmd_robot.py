"""``relbeh robot SCENARIO --id ROBOT``: one robot's decision layers, in this process.

The robot runs on the wall clock at the scenario's decision rate over a transport
(Eclipse Zenoh, peer mode, explicit endpoints, multicast scouting off); the world it
senses and acts in is another process (``relbeh team`` starts both). Frames are
authenticated with the team key (``--key-file`` or ``RELBEH_TEAM_KEY``, never the
scenario). The team's clock: ``--epoch`` (UNIX seconds of tick 0), or, with
``--epoch -``, the robot prints ``ready`` once set up and reads the epoch from stdin.

It stops at the scenario's duration, after its own commitment ended and ``stop.after``
passed, on SIGTERM, or when the process that started it is gone. At the end it prints
one JSON object (ticks, lateness, drops per reason, CPU seconds). Exit 0, or 2 for a
scenario, key or transport problem.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path
from typing import Annotated

import typer

from relbeh_cli.common import EXIT_OK, OutputFormat, usage_error


def robot(
    scenario: Annotated[Path, typer.Argument(help="Scenario file (TOML).", show_default=False)],
    robot_id: Annotated[str, typer.Option("--id", help="Which robot of the scenario.")],
    epoch: Annotated[
        str, typer.Option("--epoch", help="UNIX time of tick 0, or '-' to read it from stdin.")
    ] = "-",
    connect: Annotated[
        list[str] | None, typer.Option("--connect", help="Zenoh endpoint to connect to.")
    ] = None,
    listen: Annotated[
        list[str] | None, typer.Option("--listen", help="Zenoh endpoint to listen on.")
    ] = None,
    key_file: Annotated[
        Path | None, typer.Option("--key-file", help="Team key file (else RELBEH_TEAM_KEY).")
    ] = None,
    trace: Annotated[
        Path | None, typer.Option("--trace", help="This robot's tick records.")
    ] = None,
    set_: Annotated[
        list[str] | None, typer.Option("--set", help="Override a scenario key: KEY=VALUE.")
    ] = None,
    output_format: Annotated[
        OutputFormat, typer.Option("--output-format", help="text or json.")
    ] = OutputFormat.json,
) -> None:
    """Run one robot of a scenario in this process, over Zenoh."""
    raise typer.Exit(
        _robot(
            scenario,
            robot_id,
            epoch,
            connect or [],
            listen or ["tcp/127.0.0.1:0"],
            key_file,
            trace,
            tuple(set_ or ()),
            output_format,
        )
    )


def _robot(
    path: Path,
    robot_id: str,
    epoch_arg: str,
    connect: list[str],
    listen: list[str],
    key_file: Path | None,
    trace: Path | None,
    overrides: tuple[str, ...],
    fmt: OutputFormat,
) -> int:
    import numpy as np

    from relbeh_cli.deploy import RobotStop, TeamError, load_team, node_report
    from runtime.deploy.node import RobotNode
    from runtime.deploy.transport import Faults, ZenohTransport
    from runtime.deploy.wire import Codec, Verifier, read_key
    from runtime.scenario import ScenarioError
    from runtime.trace import TraceWriter

    try:
        team = load_team(path, overrides)
        key = read_key(str(key_file) if key_file else None, dict(os.environ))
    except ScenarioError as exc:
        return usage_error("; ".join(exc.lines()), fmt)
    except (TeamError, ValueError, OSError) as exc:
        return usage_error(str(exc), fmt)
    spec = team.specs.get(robot_id)
    if spec is None:
        return usage_error(f"no robot {robot_id!r} in the scenario ({sorted(team.specs)})", fmt)
    boot = int(time.time() * 1000)
    seed = np.random.SeedSequence([team.scenario.seed, sorted(team.specs).index(robot_id), boot])
    try:
        transport = ZenohTransport(
            team.name,
            robot_id,
            listen,
            connect,
            faults=Faults(team.radio, np.random.default_rng(seed)),
            clock=time.time,
        )
    except Exception as exc:  # zenoh raises its own error type
        return usage_error(f"cannot open the Zenoh session: {exc}", fmt)
    codec = Codec(team.name, key, boot)
    verifier = Verifier(team.name, key, frozenset(team.specs))
    node = RobotNode(spec, transport, codec, verifier, team.period, 0.0)
    stop_flag = [False]
    signal.signal(signal.SIGTERM, lambda *_: stop_flag.__setitem__(0, True))
    parent = os.getppid()
    if epoch_arg == "-":
        sys.stdout.write("ready\n")
        sys.stdout.flush()
        line = sys.stdin.readline()
        try:
            node.epoch = float(line)
        except ValueError:
            transport.close()
            return usage_error(f"expected the epoch on stdin, got {line.strip()!r}", fmt)
    else:
        try:
            node.epoch = float(epoch_arg)
        except ValueError:
            transport.close()
            return usage_error(f"--epoch must be a number or '-', got {epoch_arg!r}", fmt)
    writer = None
    fh = None
    if trace is not None:
        fh = open(trace, "w", encoding="utf-8")  # noqa: SIM115 - closed below
        writer = TraceWriter(fh, {"robot": robot_id, "scenario": team.scenario.name})
    stop = RobotStop(team.scenario)

    def sink(rec) -> None:
        if writer is not None:
            writer.write(rec)
            fh.flush()  # line by line: a killed robot leaves what it did

    cpu0, main0 = time.process_time(), time.thread_time()
    try:
        node.run(
            team.scenario.duration,
            sink,
            stop,
            running=lambda: not stop_flag[0] and os.getppid() == parent,
        )
    finally:
        transport.close()
        if fh is not None:
            fh.close()
    report = node_report(node, time.process_time() - cpu0)
    # the decision loop's own share; the rest is the transport's threads (Zenoh's runtime)
    report["cpu_loop_s"] = time.thread_time() - main0
    sys.stdout.write(json.dumps(report) + "\n")
    return EXIT_OK


def register(app: typer.Typer) -> None:
    app.command("robot")(robot)
