"""A TOML data file being validated: typed getters that name the file and the key on failure."""

from __future__ import annotations

import importlib.util
import math
import tomllib
from pathlib import Path

from game.errors import DataError


def _data_dir() -> Path:
    """data/: the checkout's folder, installed as the package footvolley_data (pyproject)."""
    spec = importlib.util.find_spec("footvolley_data")
    if spec is None or not spec.submodule_search_locations:
        raise DataError("the data files are not installed (no package footvolley_data): reinstall footvolley")
    return Path(list(spec.submodule_search_locations)[0]).resolve()


DATA_DIR = _data_dir()


class Table:
    """A TOML table being validated: typed getters that name file and key on failure."""

    def __init__(self, values: dict, path: Path, prefix: str = ""):
        self.values = values
        self.path = path
        self.prefix = prefix
        self._seen: set[str] = set()

    def _where(self, key: str) -> str:
        return f"{self.path}: {self.prefix}{key}"

    def _get(self, key: str):
        self._seen.add(key)
        if key not in self.values:
            raise DataError(f"{self._where(key)}: missing")
        return self.values[key]

    def number(self, key: str, low: float = -math.inf, high: float = math.inf, *, low_open: bool = False) -> float:
        """A number in [low, high] (or (low, high] with low_open), as a float."""
        return float(self._numeric(key, low, high, integer=False, low_open=low_open))

    def integer(self, key: str, low: int, high: int) -> int:
        """An integer in [low, high] (a TOML integer: 3.0 is refused)."""
        return int(self._numeric(key, low, high, integer=True, low_open=False))

    def _numeric(self, key: str, low: float, high: float, *, integer: bool, low_open: bool) -> int | float:
        value = self._get(key)
        kind = "an integer" if integer else "a number"
        if isinstance(value, bool) or not isinstance(value, (int, float)) or (integer and not isinstance(value, int)):
            raise DataError(f"{self._where(key)}: expected {kind}, got {value!r}")
        if not math.isfinite(value) or value < low or value > high or (low_open and value == low):
            lo = "(" if low_open else "["
            raise DataError(f"{self._where(key)}: expected {kind} in {lo}{low}, {high}], got {value!r}")
        return value

    def table(self, key: str) -> Table:
        value = self._get(key)
        if not isinstance(value, dict):
            raise DataError(f"{self._where(key)}: expected a table, got {value!r}")
        return Table(value, self.path, f"{self.prefix}{key}.")

    def tables(self, key: str, required: bool = True) -> list[Table]:
        """An array of tables ([[key]]); absent means empty unless required."""
        self._seen.add(key)
        value = self.values.get(key, None)
        if value is None and not required:
            return []
        if not isinstance(value, list) or not value or not all(isinstance(v, dict) for v in value):
            raise DataError(f"{self._where(key)}: expected one or more [[{key}]] tables")
        return [Table(v, self.path, f"{self.prefix}{key}[{i}].") for i, v in enumerate(value)]

    def string(self, key: str, allow_empty: bool = False) -> str:
        value = self._get(key)
        if not isinstance(value, str) or (not value and not allow_empty):
            raise DataError(f"{self._where(key)}: expected a{'' if allow_empty else ' non-empty'} string, got {value!r}")
        return value

    def strings(self, key: str) -> list[str]:
        value = self._get(key)
        if not isinstance(value, list) or not value or not all(isinstance(v, str) and v for v in value):
            raise DataError(f"{self._where(key)}: expected a list of names, got {value!r}")
        return value

    def integers(self, key: str, length: int | None = None) -> list[int]:
        """A list of integers (of `length` of them, if given)."""
        return [int(v) for v in self._list(key, length, integer=True)]

    def numbers(self, key: str, length: int | None = None) -> list[float]:
        """A list of finite numbers (of `length` of them, if given), as floats."""
        return [float(v) for v in self._list(key, length, integer=False)]

    def _list(self, key: str, length: int | None, *, integer: bool) -> list[int | float]:
        value = self._get(key)
        ok = isinstance(value, list) and value and all(
            isinstance(v, int if integer else (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in value)
        if not ok or (length is not None and len(value) != length):
            size = f"{length} " if length else ""
            raise DataError(f"{self._where(key)}: expected a list of {size}{'integers' if integer else 'numbers'}, got {value!r}")
        return value

    def file(self, key: str) -> Path:
        """A path relative to this data file, which must exist."""
        name = self.string(key)
        try:  # a name too long, or with a NUL, is an OSError or a ValueError from the OS's calls
            path = (self.path.parent / name).resolve()
            found = path.is_file()
        except (OSError, ValueError):
            found = False
        if not found:
            raise DataError(f"{self._where(key)}: no such file {name[:200]!r}")
        return path

    def colour(self, key: str) -> tuple[int, int, int]:
        values = self.integers(key, 3)
        if not all(0 <= v <= 255 for v in values):
            raise self.error(key, f"expected three integers from 0 to 255, got {values}")
        return (values[0], values[1], values[2])

    def error(self, key: str, message: str) -> DataError:
        return DataError(f"{self._where(key)}: {message}")

    def done(self) -> None:
        unknown = sorted(set(self.values) - self._seen)
        if unknown:
            raise DataError(f"{self._where(unknown[0])}: unknown key (known: {', '.join(sorted(self._seen))})")


def read_toml(path: str | Path) -> Table:
    path = Path(path)
    try:
        with open(path, "rb") as f:
            return Table(tomllib.load(f), path)
    except FileNotFoundError:
        raise DataError(f"{path}: no such file") from None
    except OSError as exc:
        raise DataError(f"{path}: cannot read ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise DataError(f"{path}: not valid TOML ({exc})") from None
    except UnicodeDecodeError as exc:
        raise DataError(f"{path}: not UTF-8 text (byte {exc.start}), so not TOML") from None
