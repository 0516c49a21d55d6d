"""Writing files whole or not at all."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[str]:
    """Yield a temporary path beside `path`; on success it replaces `path` in one rename,
    on any error it is removed and `path` is untouched."""
    final = os.fspath(path)
    root, ext = os.path.splitext(final)
    tmp = f"{root}.tmp-{os.getpid()}{ext}"  # same extension: some writers choose the format by it
    try:
        yield tmp
        os.replace(tmp, final)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
