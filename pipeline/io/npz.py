"""Deterministic ``.npz`` files (the ``--candidates`` dump): same arrays, same bytes.

``numpy.savez_compressed`` stamps every member with the current time; here every member gets the
fixed ZIP epoch (1980-01-01), so identical plans give identical files. ``numpy.load`` reads them.
"""

from __future__ import annotations

import io
import zipfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from pipeline.io.atomic import write_atomic

_EPOCH = (1980, 1, 1, 0, 0, 0)


def write_npz(path: str | Path, arrays: Mapping[str, np.ndarray]) -> Path:
    """Write ``arrays`` (name -> array, no object arrays) as a deflate-compressed ``.npz``, atomically."""

    def write(f) -> None:
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as z:
            for name, a in arrays.items():
                member = io.BytesIO()
                np.save(member, np.asarray(a), allow_pickle=False)
                info = zipfile.ZipInfo(f"{name}.npy", date_time=_EPOCH)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                z.writestr(info, member.getvalue())
        f.write(buf.getvalue())

    return write_atomic(path, write)


__all__ = ["write_npz"]
