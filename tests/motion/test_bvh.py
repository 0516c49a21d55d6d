import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from engine.motion.bvh import BvhError, parse_bvh, read_bvh, write_bvh
from tests.support import ROOT

CLIP = ROOT / "data" / "mocap" / "10_06.bvh"

SMALL = """HIERARCHY
ROOT hip
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation
\tJOINT knee
\t{
\t\tOFFSET 0 -1.5e0 0
\t\tCHANNELS 3 Xrotation Zrotation Yrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0 -2 0.5
\t\t}
\t}
\tJOINT arm
\t{
\t\tOFFSET 1 0 0
\t\tCHANNELS 6 Zrotation Xposition Yposition Zposition Xrotation Yrotation
\t}
}
MOTION
Frames: 2
Frame Time: 0.04
0 1 0 10 20 30 1E1 -5 2.5 1 2 3 4 5 6
1 1 0 15 25 35 0 0 0 0 0 0 0 0 0
"""


def test_reads_the_real_clip_and_round_trips_exactly(tmp_path):
    m = read_bvh(CLIP)
    assert m.frames == 573 and m.values.shape == (573, 96)
    assert abs(m.frame_time - 0.0083333) < 1e-12
    assert len(m.skeleton.names) == 38 and int(m.skeleton.is_end.sum()) == 7
    out = tmp_path / "copy.bvh"
    write_bvh(m, out)
    again = read_bvh(out)
    assert np.array_equal(again.values, m.values)
    assert np.array_equal(again.skeleton.offsets, m.skeleton.offsets)
    assert again.skeleton.names == m.skeleton.names and again.skeleton.channels == m.skeleton.channels
    assert again.frame_time == m.frame_time


def test_any_channel_order_crlf_tabs_exponents_and_end_sites(tmp_path):
    crlf = SMALL.replace("\n", "\r\n")
    m = parse_bvh(crlf, "small.bvh")
    assert m.skeleton.names == ["hip", "knee", "knee_End", "arm"]
    assert m.skeleton.channels[1] == ("Xrotation", "Zrotation", "Yrotation")
    assert m.skeleton.channels[3][0] == "Zrotation"
    assert m.values[0, 6] == 10.0 and m.skeleton.offsets[1, 1] == -1.5
    path = tmp_path / "s.bvh"
    write_bvh(m, path)
    assert np.array_equal(read_bvh(path).values, m.values)


@pytest.mark.parametrize("edit, message", [
    (("1 1 0 15 25 35 0 0 0 0 0 0 0 0 0\n", ""), "truncated motion: 'Frames: 2' but 1 frame lines"),
    (("0 1 0 10 20 30", "0 1 0 10 20"), ":24: frame 0 has 14 values, the hierarchy has 15"),
    (("Xrotation Zrotation Yrotation", "Xrotation Wrotation Yrotation"), ":9: unknown channel 'Wrotation' of knee"),
    (("1E1 -5", "nan -5"), ":24: frame 0 has a value that is not finite"),
    (("Frame Time: 0.04", "Frame Time: 0"), ":23: Frame Time must be positive"),
    (("Frame Time: 0.04", "Frame Time: -1"), ":23: Frame Time must be positive"),
    (("\t}\n}\nMOTION", "\t}\nMOTION"), "file ends where '}' or a JOINT or End Site was expected"),
    (("\t}\n}\nMOTION", "\t}\n}\n}\nMOTION"), ":21: unbalanced braces"),
    (("OFFSET 0 -2 0.5", "OFFSET 0 -2"), ":13: End Site OFFSET: '}' is not a number"),
    (("CHANNELS 3 Xrotation", "CHANNELS 9 Xrotation"), ":9: channel count of knee must be 0 to 6"),
    (("Frames: 2", "Frames: two"), ":22: expected 'Frames: <count>'"),
    (("1 1 0 15 25", "1 1 x 15 25"), ":25: frame 1: 'x' is not a number"),
])
def test_bad_files_raise_one_error_naming_file_and_line(edit, message):
    text = SMALL.replace(*edit)
    assert text != SMALL
    with pytest.raises(BvhError) as info:
        parse_bvh(text, "bad.bvh")
    assert str(info.value).startswith("bad.bvh:")
    assert message in str(info.value)


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(BvhError, match="no such file"):
        read_bvh(tmp_path / "nope.bvh")
    junk = tmp_path / "junk.bvh"
    junk.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(BvhError, match="junk.bvh"):
        read_bvh(junk)


@settings(max_examples=300, deadline=None)
@given(st.integers(0, len(SMALL) - 1), st.integers(0, 40), st.text(alphabet="{} \n\tx0.-e9JOINTEnd", max_size=6))
def test_any_corruption_gives_a_bvh_error_or_a_valid_motion(start, length, insert):
    text = SMALL[:start] + insert + SMALL[start + length:]
    try:
        m = parse_bvh(text, "fuzz.bvh")
    except BvhError as exc:
        assert str(exc).startswith("fuzz.bvh:")
        return
    assert m.values.shape == (m.frames, m.skeleton.channel_count)
    assert np.all(np.isfinite(m.values))
