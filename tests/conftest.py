"""Test set-up: headless GL before any pyglet import, and the REQUIRE_GL guard.

Rendering tests carry the `gl` marker. Where GL cannot start they are skipped, except
when REQUIRE_GL is set (./run test and CI set it): then the failure is an error.
"""

import os
import sys

import pytest

os.environ.setdefault("PYGLET_HEADLESS", "1")
os.environ.setdefault("PYGLET_DEBUG_GL", "0")

from tests.support import ROOT

if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def _probe_gl():
    try:
        import pyglet

        pyglet.options["headless"] = True
        import pyglet.window

        pyglet.window.Window(16, 16, visible=False).close()
        return None
    except Exception as exc:  # any failure means: no usable GL here
        return f"{type(exc).__module__}.{type(exc).__name__}: {exc}"


_GL_ERROR = _probe_gl()
if _GL_ERROR and os.environ.get("REQUIRE_GL"):
    raise RuntimeError(f"REQUIRE_GL is set but OpenGL does not start: {_GL_ERROR}")


def pytest_addoption(parser):
    parser.addoption("--hardware", action="store_true", help="run tests that need a real device")


def pytest_collection_modifyitems(config, items):
    # Hardware tests are opt-in: without --hardware they are deselected, so a run without
    # the device never counts them, as passed or as skipped.
    if not config.getoption("--hardware"):
        hardware = [item for item in items if "hardware" in item.keywords]
        if hardware:
            config.hook.pytest_deselected(items=hardware)
            items[:] = [item for item in items if "hardware" not in item.keywords]
    for item in items:
        if "gl" in item.keywords and _GL_ERROR:
            item.add_marker(pytest.mark.skip(reason=f"no OpenGL: {_GL_ERROR}"))




@pytest.fixture
def pty_pair():
    """(master fd, slave tty name) of a pseudo-terminal: a serial port with no device, whose
    other end a test's fake firmware writes to."""
    master, slave = os.openpty()
    yield master, os.ttyname(slave)
    for fd in (master, slave):
        try:
            os.close(fd)
        except OSError:
            pass
