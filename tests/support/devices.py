"""Scripted devices with the interfaces of the real libraries, for tests without hardware.

FakeHidDevice has the methods of cython-hidapi's `hid.device` (open, open_path, read with
a timeout, write, get_feature_report, send_feature_report, close); `read` returns a list
of ints with the report id first, and [] when nothing is due on the fake clock.
"""

from __future__ import annotations

import os
import struct
import threading

import numpy as np

from engine.sensors import dualshock, joycon


class FakeClock:
    def __init__(self):
        self.now = 0.0


class FakeHidDevice:
    def __init__(self, clock: FakeClock):
        self.clock = clock
        self.replies: list[bytes] = []
        self.stream: list[tuple[float, bytes]] = []   # (time due, report)
        self.written: list[bytes] = []
        self.opened = False
        self.unplugged = False

    def open(self, vendor_id=0, product_id=0, serial_number=None):
        self._check()
        self.opened = True

    def open_path(self, path):
        self.open()

    def _check(self):
        if self.unplugged:
            raise OSError("read error")

    def read(self, max_length, timeout_ms=0):
        self._check()
        if self.replies:
            return list(self.replies.pop(0)[:max_length])
        if self.stream and self.stream[0][0] <= self.clock.now + 1e-12:
            return list(self.stream.pop(0)[1][:max_length])
        return []

    def write(self, data):
        self._check()
        self.written.append(bytes(data))
        self.answer(bytes(data))
        return len(data)

    def answer(self, data: bytes) -> None:
        pass

    def get_feature_report(self, report_id, max_length):
        self._check()
        raise OSError("no such feature report")

    def send_feature_report(self, data):
        self._check()
        return len(data)

    def close(self):
        self.opened = False


# Factory calibration of the dekuNukem notes' typical values (spi_flash_notes.md).
JOYCON_CAL = joycon.Calibration(np.array([-80.0, -327.0, 224.0]), np.array([16384.0] * 3),
                                np.array([14.0, -33.0, -48.0]), np.array([13371.0] * 3))


class FakeJoyCon(FakeHidDevice):
    """Answers subcommands with 0x21 ACKs and SPI data; after 0x03 0x30 it streams the
    reports given to `play` at 15 ms, three samples each."""

    def __init__(self, clock, side="R", calibration=JOYCON_CAL, user_calibration=None):
        super().__init__(clock)
        self.side = side
        self.spi = {joycon.FACTORY_CALIBRATION: calibration.encode(),
                    joycon.USER_CALIBRATION_MAGIC: b"\xb2\xa1" if user_calibration else b"\xff\xff"}
        if user_calibration:
            self.spi[joycon.USER_CALIBRATION] = user_calibration.encode()
        self.commands: list[int] = []
        self.mode = None
        self.pending: list[bytes] = []

    def answer(self, data: bytes) -> None:
        if data[0] != 0x01:
            return
        command, args = data[10], data[11:]
        self.commands.append(command)
        payload = b""
        if command == joycon.SPI_READ:
            address, size = struct.unpack_from("<IB", args)
            payload = args[:5] + self.spi[address][:size]
        elif command == joycon.REPORT_MODE:
            self.mode = args[0]
        reply = bytes([0x21, 0, 0x8E, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0x90 if payload else 0x80, command]) + payload
        self.replies.append(reply.ljust(joycon.REPORT_BYTES, b"\x00"))

    def play(self, raw: np.ndarray, start: float) -> None:
        """raw (n, 6) counts at 200 Hz, as reports due every 15 ms from `start`."""
        for k in range(raw.shape[0] // 3):
            self.stream.append((start + k * 0.015, joycon.encode_full_report(k, raw[3 * k:3 * k + 3])))

    def read(self, max_length, timeout_ms=0):
        if self.mode != joycon.FULL_MODE and not self.replies:
            self._check()
            return []
        return super().read(max_length, timeout_ms)


class FakeDualShock(FakeHidDevice):
    """A DS4 or DualSense: short 0x01 reports over Bluetooth until the calibration feature
    report is read, then full reports with their CRC."""

    def __init__(self, clock, layout: dualshock.Layout, calibration: dualshock.Calibration):
        super().__init__(clock)
        self.layout, self.calibration = layout, calibration
        self.full = not layout.bluetooth

    def get_feature_report(self, report_id, max_length):
        self._check()
        if report_id != self.layout.calibration_id:
            raise OSError("no such feature report")
        self.full = True
        return list(self.calibration.encode(self.layout)[:max_length])

    def read(self, max_length, timeout_ms=0):
        self._check()
        if not self.full:
            return [0x01] + [0x80] * 9 if self.stream and self.stream[0][0] <= self.clock.now else []
        return super().read(max_length, timeout_ms)


def hid_info(vendor: int, product: int, bluetooth: bool = False) -> dict:
    return {"vendor_id": vendor, "product_id": product, "path": b"/dev/hidraw-fake",
            "bus_type": 2 if bluetooth else 1, "product_string": "fake", "backend": "fake"}


class Firmware(threading.Thread):
    """Fake serial firmware: writes `chunks` to the master side of a pty, one os.write
    each, so frames reach the port split wherever the chunks end."""

    def __init__(self, master: int, chunks: list[bytes]):
        super().__init__(daemon=True)
        self.master, self.chunks = master, chunks

    def run(self):
        for c in self.chunks:
            os.write(self.master, c)


class PacedFirmware:
    """Fake serial firmware on the simulation's clock: `pump(now)`, called every tick, writes
    (one os.write each) the chunks a link of `baud` (10 bits a byte) has sent since the
    first pump. So frames reach the port split wherever the chunks end, at a real serial
    rate, and when they arrive depends on the simulated time alone, never on how a thread
    is scheduled (a writer thread starves while the game's thread holds the GIL)."""

    def __init__(self, master: int, chunks: list[bytes], baud: int):
        self.master, self.chunks, self.bytes_per_second = master, chunks, baud / 10.0
        self.start: float | None = None
        self.sent = self.written = 0

    def pump(self, now: float) -> None:
        if self.start is None:
            self.start = now
        due = (now - self.start) * self.bytes_per_second
        while self.sent < len(self.chunks) and self.written + len(self.chunks[self.sent]) <= due:
            os.write(self.master, self.chunks[self.sent])
            self.written += len(self.chunks[self.sent])
            self.sent += 1

    @property
    def done(self) -> bool:
        return self.sent == len(self.chunks)


def pieces(data: bytes, size: int) -> list[bytes]:
    return [data[i:i + size] for i in range(0, len(data), size)]


DS4_CAL = dualshock.Calibration(np.zeros(3), np.array([0x22FE] * 3, float), np.array([-(0x10000 - 0xDCF4)] * 3, float),
                                540.0, 540.0, np.array([0x20D3] * 3, float), np.array([-(0x10000 - 0xDF07)] * 3, float))


def joycon_counts(acc, gyro, rng):
    """Counts a Joy-Con at +-16 g and +-2000 deg/s sends for these g and deg/s, through its
    factory calibration, with bias and noise (the note's noise ranges)."""
    cal = JOYCON_CAL
    acc_c = acc * (cal.acc_coeff - cal.acc_origin) / 4.0 / 2.0 + rng.normal(0, 20, acc.shape)
    gyro_c = gyro * (cal.gyro_coeff - cal.gyro_offset) / 936.0 + cal.gyro_offset + 25 + rng.normal(0, 8, gyro.shape)
    return np.clip(np.round(np.column_stack([acc_c, gyro_c])), -32767, 32767)
