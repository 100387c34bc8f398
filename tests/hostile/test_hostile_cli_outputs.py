"""Outputs: never an input, never a device or FIFO; ``fmt`` keeps links and modes; every
output gets the same permissions; no temporary file survives an error, a full disk,
SIGINT or SIGTERM (issue 10)."""

from __future__ import annotations

import os
import resource
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hostile_cli_helpers import no_crash, project, relbeh, strict_json

UNFORMATTED = (
    "behaviour b {\n  roles kicker, receiver\n    initiator kicker\n"
    "  setup {\n request when has_ball\n accept when kicker.state == request }\n"
    "  loop { go after accept }\n"
    "  switch { go when me == kicker and receiver.state == accept\n"
    "    done when me == receiver and succeeded(intercept)\n    failed from * when failed }\n"
    "  table {\n states: go\n kicker: standBy\n receiver: intercept }\n}\n"
)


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
def test_run_refuses_an_output_that_is_one_of_its_inputs(tmp_path, option, target):
    root = project(tmp_path)
    before = (root / target).read_bytes()
    res = relbeh("run", "scenarios/pass.toml", option, target, cwd=root)
    assert res.returncode == 2 and "is an input of this command" in res.stderr, res.stderr
    assert (root / target).read_bytes() == before
    assert _temporaries(root) == []


def test_an_input_reached_through_a_hard_link_or_symlink_is_still_an_input(tmp_path):
    root = project(tmp_path)
    os.link(root / "behaviours" / "pass.rb", root / "hard.png")
    os.symlink(root / "scenarios" / "pass.toml", root / "soft.jsonl")
    for option, out in (("--plot", "hard.png"), ("--trace", "soft.jsonl")):
        res = relbeh("run", "scenarios/pass.toml", option, out, "--output-format", "json", cwd=root)
        assert res.returncode == 2, res.stderr
        assert "is an input" in strict_json(res.stdout)["error"]["message"]
    assert (root / "soft.jsonl").is_symlink()


def test_compile_refuses_to_write_over_its_source_or_an_import(tmp_path):
    root = project(tmp_path)
    src = root / "behaviours" / "integrated_pass.rb"
    before = {p.name: p.read_bytes() for p in (root / "behaviours").iterdir()}
    for out in ("behaviours/integrated_pass.rb", "behaviours/pass.rb"):  # pass.rb is imported
        res = relbeh("compile", str(src), "-o", out, cwd=root)
        assert res.returncode == 2 and "is an input" in res.stderr, res.stderr
    assert {p.name: p.read_bytes() for p in (root / "behaviours").iterdir()} == before


def test_an_existing_output_that_is_not_a_regular_file_is_left_alone(tmp_path):
    root = project(tmp_path)
    fifo = root / "out.fifo"
    os.mkfifo(fifo)
    (root / "out.dir").mkdir()
    for out in ("out.fifo", "out.dir", "/dev/null"):
        res = relbeh("compile", "behaviours/pass.rb", "-o", out, cwd=root, timeout=60)
        assert res.returncode == 2 and "not a regular file" in res.stderr, res.stderr
        res = relbeh("run", "scenarios/pass.toml", "--plot", out, "--until", "0.5", cwd=root)
        assert res.returncode == 2 and "not a regular file" in res.stderr, res.stderr
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and (root / "out.dir").is_dir()
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    assert _temporaries(root) == []


def test_fmt_follows_symlinks_and_keeps_modes_and_hard_links(tmp_path):
    real = tmp_path / "real.rb"
    real.write_text(UNFORMATTED, encoding="utf-8")
    real.chmod(0o640)
    os.symlink("real.rb", tmp_path / "link.rb")
    os.link(real, tmp_path / "other_name.rb")
    inode = real.stat().st_ino
    res = relbeh("fmt", "link.rb", cwd=tmp_path)
    assert res.returncode == 0 and "reformatted link.rb" in res.stdout, res.stderr
    assert (tmp_path / "link.rb").is_symlink()
    new = real.read_text(encoding="utf-8")
    assert new != UNFORMATTED and "\n  initiator kicker\n" in new
    assert real.stat().st_ino == inode and real.stat().st_nlink == 2
    assert (tmp_path / "other_name.rb").read_text(encoding="utf-8") == new
    assert stat.S_IMODE(real.stat().st_mode) == 0o640
    # a file with one link is replaced atomically and still keeps its mode
    single = tmp_path / "single.rb"
    single.write_text(UNFORMATTED, encoding="utf-8")
    single.chmod(0o600)
    assert relbeh("fmt", "single.rb", cwd=tmp_path).returncode == 0
    assert stat.S_IMODE(single.stat().st_mode) == 0o600
    assert relbeh("fmt", "--check", "single.rb", "link.rb", cwd=tmp_path).returncode == 0
    assert _temporaries(tmp_path) == []


def test_every_output_gets_the_permissions_a_plain_open_would_give(tmp_path):
    root = project(tmp_path)

    def umask_022() -> None:
        os.umask(0o022)

    res = relbeh(
        "run", "scenarios/pass.toml", "--trace", "t.jsonl", "--plot", "p.png",
        "--replay", "r.html", "--until", "1", cwd=root, preexec_fn=umask_022,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    res = relbeh("compile", "behaviours/pass.rb", "-o", "c.json", cwd=root, preexec_fn=umask_022)
    assert res.returncode == 0, res.stderr
    res = relbeh(
        "check", "behaviours/pass.rb", "--loss", "3", "--save-trace", "cex.json",
        cwd=root, preexec_fn=umask_022,
    )  # fmt: skip
    assert res.returncode == 1, res.stderr
    modes = {
        name: stat.S_IMODE((root / name).stat().st_mode)
        for name in ("t.jsonl", "p.png", "r.html", "c.json", "cex.json")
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


def test_a_full_disk_leaves_no_temporary_file(tmp_path):
    """ENOSPC itself, on a 64 kB tmpfs (needs the right to mount: root in CI)."""
    root = project(tmp_path)
    disk = tmp_path / "disk"
    disk.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(disk)]).returncode:
        pytest.skip("cannot mount a tmpfs here (not root); the EFBIG test covers the path")
    try:
        res = relbeh("run", "scenarios/pass.toml", "--plot", str(disk / "p.png"), cwd=root)
        no_crash(res)
        res = relbeh("run", "scenarios/pass.toml", "--trace", str(disk / "t.jsonl"), cwd=root)
        assert res.returncode == 2 and "No space left" in res.stderr, res.stderr
        assert os.listdir(disk) in ([], ["p.png"])
    finally:
        subprocess.run(["umount", str(disk)], check=False)
