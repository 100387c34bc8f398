"""The suite proves it needs nothing from outside its virtual environment.

With ``RELBEH_ISOLATION=1`` (``.ci/run`` sets it for the README's test command) every
test process fails the run when

* a module it imported was loaded from outside the interpreter's virtual environment,
  its standard library and this repository (a package that only happened to be
  installed on the machine), or a ``sys.path`` entry points outside them (a ``.pth``
  file sharing another environment's packages);
* a test starts a subprocess with a bare ``python``/``python3`` found on ``PATH``
  instead of ``sys.executable`` (it would run whatever interpreter the machine has).

The checks themselves are in ``tests/isolation.py``.

Without the variable nothing is checked: a developer's venv may share packages (the
helpers' venvs do, through a ``.pth`` line).

It also holds the fixtures shared by every test folder: a real browser (Debian's
chromium driven by playwright, one per test module with a fresh profile) for the
pages relbeh writes or serves; tests that need it are skipped only when chromium or
playwright is missing (``.ci/run`` installs both).
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest
from isolation import bare_python, outsiders

CHECK = os.environ.get("RELBEH_ISOLATION") == "1"

if CHECK:
    _popen_init = subprocess.Popen.__init__

    def _checked_init(self, args, *rest, **kwargs):
        bare = bare_python(args)
        if bare is not None:
            raise AssertionError(
                f"a test runs a bare {bare!r} from PATH: use sys.executable ({args!r})"
            )
        _popen_init(self, args, *rest, **kwargs)

    subprocess.Popen.__init__ = _checked_init  # type: ignore[method-assign]


@pytest.fixture(autouse=True, scope="session")
def _isolation():
    """After the last test of this process: nothing came from outside."""
    yield
    if CHECK:
        bad = outsiders()
        assert not bad, "the tests used things from outside the venv:\n" + "\n".join(bad)


CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def _chromium() -> str | None:
    for name in ("/usr/bin/chromium", "chromium"):
        found = shutil.which(name)
        if found:
            return found
    return None


@pytest.fixture(scope="module")
def browser_context(tmp_path_factory: pytest.TempPathFactory):
    """A playwright browser context of chromium (one per test module: playwright's sync
    API keeps an event loop running while it is open, which must not outlive the
    module, or the asyncio tests a worker runs next, such as the LSP's, cannot start)."""
    sync_api = pytest.importorskip("playwright.sync_api")
    exe = _chromium()
    if exe is None:
        pytest.skip("chromium is not installed (.ci/run installs it)")
    profile: Path = tmp_path_factory.mktemp("chromium-profile")
    with sync_api.sync_playwright() as pw:
        context = pw.chromium.launch_persistent_context(
            str(profile),
            executable_path=exe,
            headless=True,
            args=CHROMIUM_ARGS,
            viewport={"width": 1100, "height": 900},
        )
        context.set_default_timeout(30_000)
        try:
            yield context
        finally:
            context.close()


@pytest.fixture
def page(browser_context):
    """A fresh page; JavaScript errors on it are collected in ``page.errors``."""
    p = browser_context.new_page()
    p.errors = []
    p.on("pageerror", lambda exc: p.errors.append(str(exc)))
    yield p
    p.close()
