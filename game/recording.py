"""`footvolley record` and `footvolley sensors`: capturing a sensor's raw input, and
listing what is connected without opening anything."""

from __future__ import annotations

import os
import time

from engine.sensors import dualshock, joycon
from engine.sensors.camera import list_cameras
from engine.sensors.capture import is_capture
from engine.sensors.spec import open_source
from engine.sensors.transports import enumerate_hid
from game.config import load_engine, load_sensors
from game.errors import UsageError
from game.user_input import sensor_spec

POLL_SECONDS = 0.001       # between polls of a live source while recording


def record(sensor: str, out: str, seconds: float | None, frames: int | None, clock=time.monotonic,
           sleep=time.sleep) -> dict:
    """Capture `sensor` into `out` until `seconds` pass, `frames` good frames arrive, a
    replayed capture or a video ends, or Ctrl-C. Written to OUT.part and renamed when it stops, so no
    .part is ever left behind: after an unexpected error too, what was recorded is kept
    as a valid capture (it is written record by record) and the error goes on; a capture
    that recorded nothing is removed."""
    config = load_sensors()
    spec = sensor_spec(sensor, config)
    if spec.kind == "replay" and not is_capture(spec.path):
        raise UsageError(f"--sensor {sensor}: record takes a live sensor or a capture (a file `record` wrote)")
    folder = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(folder):
        raise UsageError(f"--out {out}: no such folder {folder}")
    part = out + ".part"
    source = open_source(spec, config.source, record_to=part)
    recorder = source.recorder
    assert recorder is not None  # asked for with record_to
    replay = spec.kind in ("replay", "video")
    replay_step = 1.0 / load_engine().clock.tick_hz  # a capture re-recorded (or a video) is stepped tick by tick
    start, now = clock(), 0.0
    failed = True
    try:
        while True:
            now = now + replay_step if replay else clock() - start
            source.poll(now)
            st = source.status
            if (seconds is not None and now >= seconds) or (frames is not None and st.frames >= frames):
                break
            if replay and source.transport.finished:
                break
            if not replay:
                sleep(POLL_SECONDS)
        failed = False
    except KeyboardInterrupt:
        failed = False
    finally:
        st = source.status
        connected = st.connected or st.frames > 0  # read before closing, which marks it disconnected
        source.close()
        recorder.close()
        if failed and not recorder.chunks:
            os.remove(part)
        else:
            os.replace(part, out)
    return {"out": out, "sensor": sensor, "seconds": now, "chunks": recorder.chunks, "frames": st.frames,
            "dropped": st.dropped, "drops": dict(sorted(st.drops.items())), "connected": connected,
            "reconnects": st.reconnects}


def _known(vid: int, pid: int) -> str:
    if vid == joycon.VENDOR and pid in joycon.PRODUCTS:
        return f"joycon:{joycon.PRODUCTS[pid]}"
    if vid == dualshock.VENDOR and (pid in dualshock.DS4_PRODUCTS or pid in dualshock.DUALSENSE_PRODUCTS):
        return "dualshock"
    return ""


def list_sensors() -> dict:
    """Serial ports with their USB ids and HID devices by id and product (nothing is opened);
    the cameras OpenCV can open (each is opened and closed)."""
    from serial.tools import list_ports


    serial = [{"device": p.device, "vid": p.vid, "pid": p.pid, "description": p.description or ""}
              for p in sorted(list_ports.comports(), key=lambda p: p.device)]
    hid = [{"vid": d.get("vendor_id", 0), "pid": d.get("product_id", 0), "product": d.get("product_string") or "",
            "backend": d["backend"], "sensor": _known(d.get("vendor_id", 0), d.get("product_id", 0))}
           for d in enumerate_hid()]
    return {"serial": serial, "hid": sorted(hid, key=lambda d: (d["vid"], d["pid"], d["backend"])), "cameras": list_cameras()}
