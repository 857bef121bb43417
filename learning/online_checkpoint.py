"""The online episode's checkpoint file: one ``.npz`` written atomically (tmp + fsync +
``os.replace``), and its reader."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from manipulation.atomic import atomic_write
from manipulation.errors import BitesimError
from manipulation.user_input import DECODE_ERRORS

CHECKPOINT_FILE = "checkpoint.npz"
CHECKPOINT_VERSION = 1


def atomic_savez(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """``np.savez`` of ``arrays`` to ``path``, atomically (manipulation/atomic.py)."""
    atomic_write(path, lambda f: np.savez(f, **arrays))


def read_checkpoint(path: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """(metadata, arrays) of a checkpoint file."""
    try:
        with np.load(path, allow_pickle=False) as f:
            arrays = {k: f[k] for k in f.files}
        meta = json.loads(str(arrays.pop("meta")))
    except DECODE_ERRORS as err:
        raise BitesimError(f"{path}: not a readable online checkpoint ({err})") from None
    if meta.get("version") != CHECKPOINT_VERSION:
        version = meta.get("version")
        raise BitesimError(f"{path}: checkpoint version {version}, expected {CHECKPOINT_VERSION}")
    return meta, arrays
