"""Byte transports: a serial port (pyserial), a UDP socket, a HID device (hidapi).

All reads are non-blocking, so the game loop polls them every frame and never waits on
a device. A device that fails raises TransportError (once, naming the device); the
source above reconnects. Serial ports are opened only where the user named them: never
by guessing.
"""

from __future__ import annotations

import socket
import sys
from typing import Any

from engine.ecs.errors import EngineError


class TransportError(EngineError):
    """A device could not be opened, or failed while open."""


class SerialTransport:
    kind = "serial"

    def __init__(self, port: str, baud: int):
        self.port, self.baud = port, baud
        self._serial: Any = None  # a pyserial port once open (pyserial ships no types)

    def open(self) -> None:
        import serial

        try:
            self._serial = serial.serial_for_url(self.port, baudrate=self.baud, timeout=0)
        except (serial.SerialException, ValueError, OSError) as exc:
            raise TransportError(f"serial port {self.port}: {exc}") from None

    def read(self, now: float = 0.0) -> list[bytes]:
        import serial

        try:
            waiting = self._serial.in_waiting
            data = self._serial.read(waiting) if waiting else b""
        except (serial.SerialException, OSError, TypeError, AttributeError) as exc:
            self.close()
            raise TransportError(f"serial port {self.port}: {exc or 'gone'}") from None
        return [data] if data else []

    def write(self, data: bytes) -> None:
        import serial

        try:
            self._serial.write(data)
        except (serial.SerialException, OSError) as exc:
            self.close()
            raise TransportError(f"serial port {self.port}: {exc}") from None

    def close(self) -> None:
        if self._serial is not None:
            try:
                self._serial.close()
            except Exception:  # noqa: BLE001 - closing a port that is already gone
                pass
            self._serial = None


class UdpTransport:
    """One datagram per frame. Binds host:port (default all interfaces)."""
    kind = "udp"
    MAX_DATAGRAM = 65535

    def __init__(self, host: str, port: int):
        self.host, self.port = host, port
        self._sock: socket.socket | None = None

    @property
    def address(self) -> tuple[str, int]:
        return self._sock.getsockname() if self._sock else (self.host, self.port)

    def open(self) -> None:
        try:
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            s.setblocking(False)
            s.bind((self.host, self.port))
        except OSError as exc:
            raise TransportError(f"UDP {self.host}:{self.port}: {exc.strerror or exc}") from None
        self._sock = s

    def read(self, now: float = 0.0) -> list[bytes]:
        out: list[bytes] = []
        while self._sock is not None:
            try:
                out.append(self._sock.recv(self.MAX_DATAGRAM))
            except BlockingIOError:
                return out
            except OSError as exc:
                self.close()
                raise TransportError(f"UDP {self.host}:{self.port}: {exc.strerror or exc}") from None
        return out

    def write(self, data: bytes) -> None:
        pass

    def close(self) -> None:
        if self._sock is not None:
            self._sock.close()
            self._sock = None


def hid_modules() -> list:
    """The hidapi backends to try, best first: on Linux `hidraw` (sees Bluetooth pads),
    then `hid` (libusb); elsewhere `hid`."""
    names = ["hidraw", "hid"] if sys.platform.startswith("linux") else ["hid"]
    out = []
    for name in names:
        try:
            out.append(__import__(name))
        except ImportError:
            continue
    return out


def enumerate_hid() -> list[dict]:
    """Every HID device the backends see (each once, by path)."""
    seen, out = set(), []
    for module in hid_modules():
        try:
            found = module.enumerate()
        except OSError:
            continue
        for d in found:
            if d.get("path") not in seen:
                seen.add(d.get("path"))
                out.append(dict(d, backend=module.__name__))
    return out


class HidTransport:
    """A HID device by vendor and one of several products. `opener` makes the device
    object (hidapi's `device()`, or a test's scripted one) and is given the path."""
    kind = "hid"
    REPORT_BYTES = 128  # more than any pad's input report

    def __init__(self, vendor: int, products: dict, opener=None, enumerate_fn=None):
        self.vendor, self.products = vendor, products
        self._opener = opener
        self._enumerate = enumerate_fn or enumerate_hid
        self.device: Any = None  # a hidapi device once open
        self.product_id: int | None = None
        self.bluetooth = False

    def open(self) -> None:
        matches = [d for d in self._enumerate() if d.get("vendor_id") == self.vendor
                   and d.get("product_id") in self.products]
        if not matches:
            names = ", ".join(f"{self.vendor:04x}:{p:04x}" for p in self.products)
            raise TransportError(f"no HID device {names} is connected")
        info = matches[0]
        try:
            if self._opener is not None:
                dev = self._opener(info)
            else:
                dev = __import__(info.get("backend", "hid")).device()
                dev.open_path(info["path"])
        except (OSError, ValueError) as exc:
            raise TransportError(f"HID {self.vendor:04x}:{info['product_id']:04x}: {exc}") from None
        self.device, self.product_id = dev, info["product_id"]
        self.bluetooth = info.get("bus_type", 0) == 2 or info.get("interface_number", 0) == -1

    def read(self, now: float = 0.0) -> list[bytes]:
        """Every report waiting now (hidapi's read with a zero timeout never blocks)."""
        out: list[bytes] = []
        while self.device is not None:
            try:
                report = bytes(self.device.read(self.REPORT_BYTES, 0) or b"")
            except (OSError, ValueError) as exc:
                raise self._lost(exc) from None
            if not report:
                break
            out.append(report)
        return out

    def write(self, data: bytes) -> None:
        try:
            self.device.write(list(data))
        except (OSError, ValueError) as exc:
            raise self._lost(exc) from None

    def feature(self, report_id: int, size: int) -> bytes:
        try:
            return bytes(self.device.get_feature_report(report_id, size))
        except (OSError, ValueError) as exc:
            raise self._lost(exc) from None

    def _lost(self, exc) -> TransportError:
        """The device failed while open: close it and say so."""
        self.close()
        return TransportError(f"HID {self.vendor:04x}:{self.product_id or 0:04x}: {exc}")

    def close(self) -> None:
        if self.device is not None:
            try:
                self.device.close()
            except Exception:  # noqa: BLE001 - the device may already be gone
                pass
            self.device = None
