"""Outputs: never an input, never a device or FIFO; ``fmt`` keeps links and modes; every
output gets the same permissions; no temporary file survives an error, a full disk,
SIGINT or SIGTERM (issue 10)."""

from __future__ import annotations

import json
import os
import resource
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hostile_cli_helpers import project, relbeh, relbeh_here, strict_json

UNFORMATTED = (
    "behaviour b {\n  roles kicker, receiver\n    initiator kicker\n"
    "  setup {\n request when has_ball\n accept when kicker.state == request }\n"
    "  loop { go after accept }\n"
    "  switch { go when me == kicker and receiver.state == accept\n"
    "    done when me == receiver and succeeded(intercept)\n    failed from * when failed }\n"
    "  table {\n states: go\n kicker: standBy\n receiver: intercept }\n}\n"
)


@pytest.fixture
def cli(capsys, monkeypatch):
    """``relbeh`` run in this process (see :func:`relbeh_here`)."""
    return lambda *args, cwd: relbeh_here(capsys, monkeypatch, *args, cwd=cwd)


def _temporaries(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.rglob(".*.tmp"))


@pytest.mark.parametrize(
    "option, target",
    [
        ("--trace", "scenarios/pass.toml"),
        ("--plot", "behaviours/pass.rb"),
        ("--replay", "behaviours/soccer_policies.rb"),
    ],
)
def test_run_refuses_an_output_that_is_one_of_its_inputs(cli, tmp_path, option, target):
    root = project(tmp_path)
    before = (root / target).read_bytes()
    res = cli("run", "scenarios/pass.toml", option, target, cwd=root)
    assert res.returncode == 2 and "is an input of this command" in res.stderr, res.stderr
    assert (root / target).read_bytes() == before
    assert _temporaries(root) == []


def test_an_input_reached_through_a_hard_link_or_symlink_is_still_an_input(cli, tmp_path):
    root = project(tmp_path)
    os.link(root / "behaviours" / "pass.rb", root / "hard.png")
    os.symlink(root / "scenarios" / "pass.toml", root / "soft.jsonl")
    for option, out in (("--plot", "hard.png"), ("--trace", "soft.jsonl")):
        res = cli("run", "scenarios/pass.toml", option, out, "--output-format", "json", cwd=root)
        assert res.returncode == 2, res.stderr
        assert "is an input" in strict_json(res.stdout)["error"]["message"]
    assert (root / "soft.jsonl").is_symlink()


def test_compile_refuses_to_write_over_its_source_or_an_import(cli, tmp_path):
    root = project(tmp_path)
    src = root / "behaviours" / "integrated_pass.rb"
    before = {p.name: p.read_bytes() for p in (root / "behaviours").iterdir()}
    for out in ("behaviours/integrated_pass.rb", "behaviours/pass.rb"):  # pass.rb is imported
        res = cli("compile", str(src), "-o", out, cwd=root)
        assert res.returncode == 2 and "is an input" in res.stderr, res.stderr
    assert {p.name: p.read_bytes() for p in (root / "behaviours").iterdir()} == before


def test_an_existing_output_that_is_not_a_regular_file_is_left_alone(cli, tmp_path):
    root = project(tmp_path)
    fifo = root / "out.fifo"
    os.mkfifo(fifo)
    (root / "out.dir").mkdir()
    for out in ("out.fifo", "out.dir", "/dev/null"):
        res = cli("compile", "behaviours/pass.rb", "-o", out, cwd=root)
        assert res.returncode == 2 and "not a regular file" in res.stderr, res.stderr
        res = cli("run", "scenarios/pass.toml", "--plot", out, "--until", "0.5", cwd=root)
        assert res.returncode == 2 and "not a regular file" in res.stderr, res.stderr
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and (root / "out.dir").is_dir()
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert _temporaries(root) == []


def test_fmt_follows_symlinks_and_keeps_modes(cli, tmp_path):
    real = tmp_path / "real.rb"
    real.write_text(UNFORMATTED, encoding="utf-8")
    real.chmod(0o640)
    os.symlink("real.rb", tmp_path / "link.rb")
    res = cli("fmt", "link.rb", cwd=tmp_path)
    assert res.returncode == 0 and "reformatted link.rb" in res.stdout, res.stderr
    assert (tmp_path / "link.rb").is_symlink()
    new = real.read_text(encoding="utf-8")
    assert new != UNFORMATTED and "\n  initiator kicker\n" in new
    assert stat.S_IMODE(real.stat().st_mode) == 0o640
    # a file with one link is replaced atomically and still keeps its mode
    single = tmp_path / "single.rb"
    single.write_text(UNFORMATTED, encoding="utf-8")
    single.chmod(0o600)
    assert cli("fmt", "single.rb", cwd=tmp_path).returncode == 0
    assert stat.S_IMODE(single.stat().st_mode) == 0o600
    assert cli("fmt", "--check", "single.rb", "link.rb", cwd=tmp_path).returncode == 0
    assert _temporaries(tmp_path) == []


def test_a_file_with_other_hard_links_is_never_rewritten_non_atomically(cli, tmp_path):
    """Replacing a hard-linked file atomically (rename) would cut it off from its other
    names; rewriting it in place could leave it half written. Both are refused: exit 2
    naming the cause, every name left as it was (issue 10, last session's left-out)."""
    real = tmp_path / "real.rb"
    real.write_text(UNFORMATTED, encoding="utf-8")
    os.link(real, tmp_path / "other_name.rb")
    inode = real.stat().st_ino
    res = cli("fmt", "real.rb", cwd=tmp_path)
    assert res.returncode == 2 and "2 hard links" in res.stderr, res.stderr
    assert "reformatted" not in res.stdout
    for name in ("real.rb", "other_name.rb"):
        path = tmp_path / name
        assert path.read_text(encoding="utf-8") == UNFORMATTED
        assert path.stat().st_ino == inode and path.stat().st_nlink == 2
    res = cli("fmt", "real.rb", "--output-format", "json", cwd=tmp_path)
    doc = json.loads(res.stdout)
    assert res.returncode == 2 and not doc["ok"] and doc["diagnostics"][0]["code"] == "RB000"
    # checking writes nothing, so it still answers
    res = cli("fmt", "--check", "real.rb", cwd=tmp_path)
    assert res.returncode == 1 and "would reformat real.rb" in res.stdout
    # any other output onto a hard-linked file is refused the same way
    root = project(tmp_path / "proj")
    (root / "out.json").write_text("{}", encoding="utf-8")
    os.link(root / "out.json", root / "alias.json")
    res = cli("compile", "behaviours/pass.rb", "-o", "out.json", cwd=root)
    assert res.returncode == 2 and "hard links" in res.stderr, res.stderr
    assert (root / "alias.json").read_text(encoding="utf-8") == "{}"
    assert _temporaries(tmp_path) == [] and _temporaries(root) == []


def test_every_output_gets_the_permissions_a_plain_open_would_give(cli, tmp_path):
    root = project(tmp_path)
    previous = os.umask(0o022)
    try:
        res = cli(
            "run", "scenarios/pass.toml", "--trace", "t.jsonl", "--plot", "p.png",
            "--replay", "r.html", "--until", "1", cwd=root,
        )  # fmt: skip
        assert res.returncode == 0, res.stderr
        assert cli("compile", "behaviours/pass.rb", "-o", "c.json", cwd=root).returncode == 0
        res = cli("check", "behaviours/pass.rb", "--loss", "3", "--save-trace", "x.json", cwd=root)
        assert res.returncode == 1, res.stderr
        assert cli("schema", "-o", "s.json", cwd=root).returncode == 0
    finally:
        os.umask(previous)
    modes = {
        name: stat.S_IMODE((root / name).stat().st_mode)
        for name in ("t.jsonl", "p.png", "r.html", "c.json", "x.json", "s.json")
    }
    assert set(modes.values()) == {0o644}, modes


def _wait_for(predicate, timeout: float = 60.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.05)
    return False


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_an_interrupted_run_leaves_no_temporary_file_and_says_so_in_json(tmp_path, sig):
    root = project(tmp_path)
    proc = subprocess.Popen(
        [
            sys.executable, "-m", "relbeh_cli", "run", "scenarios/pass.toml",
            "--set", "stop.on=[]", "--until", "600", "--trace", "long.jsonl",
            "--output-format", "json",
        ],
        cwd=root, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        # a background test runner may ignore SIGINT, and a child would inherit that
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip
    try:
        # the signal comes once ticks are being written (an interrupt during an import
        # of numpy's can be swallowed by numpy itself)
        assert _wait_for(
            lambda: any(p.stat().st_size > 20_000 for p in root.glob(".long.jsonl.*.tmp"))
        ), "the trace was never started"
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 2, err
    doc = strict_json(out)
    assert doc["ok"] is False and doc["error"]["kind"] == "interrupted", doc
    assert _temporaries(root) == [] and not (root / "long.jsonl").exists()


def _limit_file_size() -> None:
    """A 64 kB file-size limit, with SIGXFSZ ignored: writes past it fail (EFBIG) as on
    a full disk, through the same code path."""
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (64 * 1024, 64 * 1024))


def test_a_write_that_fails_midway_leaves_no_temporary_file(tmp_path):
    root = project(tmp_path)
    res = relbeh(
        "run", "scenarios/pass.toml", "--trace", "t.jsonl", "--output-format", "json",
        "--set", "stop.on=[]", "--until", "20", cwd=root, preexec_fn=_limit_file_size,
    )  # fmt: skip
    assert res.returncode == 2, res.stderr
    assert "cannot write the trace" in strict_json(res.stdout)["error"]["message"]
    assert _temporaries(root) == [] and not (root / "t.jsonl").exists()


def test_a_full_disk_leaves_no_temporary_file(cli, tmp_path):
    """ENOSPC itself, on a 64 kB tmpfs (needs the right to mount: root in CI)."""
    root = project(tmp_path)
    disk = tmp_path / "disk"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(disk)]).returncode:
        pytest.skip("cannot mount a tmpfs here (not root); the EFBIG test covers the path")
    try:
        res = cli(
            "run", "scenarios/pass.toml", "--set", "stop.on=[]", "--until", "20",
            "--trace", str(disk / "t.jsonl"), "--output-format", "json", cwd=root,
        )  # fmt: skip
        assert res.returncode == 2, res.stderr
        assert "No space left" in strict_json(res.stdout)["error"]["message"]
        assert os.listdir(disk) == []
    finally:
        subprocess.run(["umount", str(disk)], check=False)
