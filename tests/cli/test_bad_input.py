"""Bad files and flags through the real command line: status 2, exactly one line on stderr
naming what and where, no traceback, and no output file written."""

import pytest

from tests.support import ROOT, run_cli

MOCAP = ROOT / "data" / "mocap"


def _files(tmp_path):
    """The bad inputs, written for the test: name -> path."""
    files = {}
    (tmp_path / "sports").mkdir()
    files["non_utf8_sport"] = tmp_path / "sports" / "bad.toml"
    files["non_utf8_sport"].write_bytes(b'name = "\xff\xfe"\n')
    files["other_names_bvh"] = tmp_path / "daz.bvh"   # a clip whose joints another tool named
    files["other_names_bvh"].write_text((MOCAP / "10_03.bvh").read_text().replace("Hips", "hip"))
    files["deep_recording"] = tmp_path / "deep.rec"
    files["deep_recording"].write_bytes(b"FVINPUT2\n" + b"[" * 30_000 + b"]" * 30_000 + b"\n")
    files["old_recording"] = tmp_path / "old.rec"
    files["old_recording"].write_bytes(b'FVINPUT1\n{"channels": {"user_joints": ["<f8", [16]]}}\n')
    files["replay_capture"] = tmp_path / "self.fvcap"  # a capture claiming it came from a replay
    files["replay_capture"].write_bytes(b'FVCAP1\n{"sensor": "replay:x", "transport": "hid", "product_id": null, '
                                        b'"bluetooth": false}\n')
    files["typeless_capture"] = tmp_path / "types.fvcap"
    files["typeless_capture"].write_bytes(b'FVCAP1\n{"sensor": 5, "transport": "hid"}\n')
    return files


CASES = [
    # (argv with {name} for a file above, what stderr must name, the output the command must not write)
    (["pass", "--from", "nan,0,0", "--to", "1,1,1"], ["--from", "nan,0,0"], None),
    (["pass", "--from", "0,1,0", "--to", "1,1,1", "--time", "1e308"], ["--time", "1e308"], None),
    (["simulate", "--ticks", "-3", "--record", "{out}"], ["--ticks"], "{out}"),
    (["check", "{non_utf8_sport}"], ["{non_utf8_sport}", "not UTF-8"], None),
    (["check", "{other_names_bvh}"], ["{other_names_bvh}", "no joint Hips"], None),
    (["simulate", "--ticks", "5", "--user-motion", "{other_names_bvh}", "--record", "{out}"],
     ["{other_names_bvh}", "no joint Hips"], "{out}"),
    (["simulate", "--ticks", "5", "--sensor", "replay:{other_names_bvh}"], ["{other_names_bvh}", "no joint Hips"], None),
    (["simulate", "--ticks", "5", "--replay", "{deep_recording}"], ["{deep_recording}", "bad header"], None),
    (["simulate", "--ticks", "5", "--replay", "{old_recording}"], ["{old_recording}", "older format"], None),
    (["simulate", "--ticks", "5", "--sensor", "replay:{replay_capture}", "--export", "{out}"],
     ["{replay_capture}", "not a device"], "{out}"),
    (["simulate", "--ticks", "5", "--sensor", "replay:{typeless_capture}"], ["{typeless_capture}", "sensor: 5"], None),
]


@pytest.mark.parametrize("argv, names, output", CASES, ids=lambda c: " ".join(c) if isinstance(c, list) else None)
def test_bad_input_is_one_line_and_status_2(tmp_path, argv, names, output):
    values = {k: str(v) for k, v in _files(tmp_path).items()} | {"out": str(tmp_path / "out" / "x.rec")}
    (tmp_path / "out").mkdir()
    r = run_cli(*(a.format(**values) for a in argv), cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    for name in names:
        assert name.format(**values) in lines[0]
    if output is not None:
        assert not (tmp_path / "out" / "x.rec").exists()
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == []


def test_a_snapshot_of_another_sport_is_refused_naming_both(tmp_path):
    snap = tmp_path / "footvolley.snap"
    made = run_cli("simulate", "--ticks", 20, "--snapshot", snap, cwd=tmp_path)
    assert made.returncode == 0, made.stderr
    r = run_cli("simulate", "--ticks", 40, "--restore", snap, "--sport", ROOT / "data" / "sports" / "jokgu.toml",
                cwd=tmp_path)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "footvolley.snap: made with other data files" in r.stderr and r.stderr.count("sport ") == 2
    again = run_cli("simulate", "--ticks", 40, "--restore", snap, cwd=tmp_path)  # its own data files: it goes on
    assert again.returncode == 0, again.stderr
