"""What the tests share: the checkout's root, the CLI in a fresh process, and (in the
modules beside this one) test-only declarations, scripted devices and synthetic sensors.

    declarations  components and events used only by the engine tests
    devices       scripted serial firmware, Joy-Con and DualShock HID devices, a fake clock
    synthetic     sensor streams synthesised from the real clips
"""

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def cli_command(*args) -> list[str]:
    """`python -m game ...` as an argument list, and the environment it runs in (this checkout first)."""
    return [sys.executable, "-m", "game", *map(str, args)]


def cli_env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def run_cli(*args, cwd=None, timeout=300):
    """Run `python -m game ...` in a fresh process; returns the CompletedProcess."""
    import subprocess

    return subprocess.run(cli_command(*args), capture_output=True, text=True, cwd=cwd or ROOT, env=cli_env(),
                          timeout=timeout)


def motions_variant(tmp_path, old, new):
    """The shipped motion data file with one text replaced, written under tmp_path."""
    text = (ROOT / "data" / "motions" / "footvolley.toml").read_text()
    assert old in text, old
    path = tmp_path / "motions" / "m.toml"
    path.parent.mkdir(exist_ok=True)
    path.write_text(text.replace(old, new, 1).replace("../mocap/", str(ROOT / "data" / "mocap") + "/"))
    return path
