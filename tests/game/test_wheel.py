"""`pip install .` gives a working footvolley: the wheel carries every package and the data
files, and runs a simulation from outside the checkout."""

import json
import os
import shutil
import site
import subprocess
import sys

import pytest

from tests.support import ROOT

pytestmark = pytest.mark.slow


def test_the_wheel_runs_a_simulation_with_its_own_data(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    for name in ("engine", "components", "systems", "game", "data"):
        shutil.copytree(ROOT / name, src / name, ignore=shutil.ignore_patterns("__pycache__"))
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "-w",
                    str(tmp_path / "dist"), str(src)], check=True, capture_output=True, cwd=tmp_path)
    wheel = next((tmp_path / "dist").glob("footvolley-*.whl"))
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    packages = next(venv.glob("lib/python3*/site-packages"))
    # numpy, numba, pip ... from this environment; a path line in a .pth does not run the
    # .pth files beside it, so this checkout's editable install stays out
    (packages / "dependencies.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    python = venv / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba")
    subprocess.run([str(python), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)], check=True,
                   capture_output=True, env=env, cwd=tmp_path)
    where = subprocess.run([str(python), "-c", "import game, game.config as c; print(game.__file__); print(c.DATA_DIR)"],
                           check=True, capture_output=True, text=True, env=env, cwd=tmp_path).stdout.split()
    assert all(p.startswith(str(packages)) for p in where), where     # the wheel's code and data, not the checkout's
    r = subprocess.run([str(venv / "bin" / "footvolley"), "simulate", "--ticks", "10", "--json"], capture_output=True,
                       text=True, env=env, cwd=tmp_path, timeout=600)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["ticks"] == 10 and out["sport"] == "footvolley" and len(out["state_hash"]) == 32
