"""The online episode's checkpoint: what a resumed episode needs to continue bit for bit,
written after every step at a cost that does not grow with the episode.

- ``checkpoint.npz``: the metadata (configuration, resources, step counter, workload, the
  step log and the policy's Generator state), written atomically (tmp + fsync +
  ``os.replace``). The policy's matrices are not stored: a resumed episode rebuilds the
  pretrained policy and replays the logged updates (context, executed action, label) in
  order, which gives the same matrices bit for bit (:meth:`OnlineEpisode.start
  <learning.online.OnlineEpisode.start>`).
- ``contexts.f64``: every step's scaled context, one float64 row per step, appended (and
  fsynced) before the metadata that counts it. Only the first ``t`` rows belong to the
  episode: a row a kill left behind without its metadata is read past, and cut off when
  the next step writes its own.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from manipulation.atomic import atomic_write
from manipulation.errors import BitesimError
from manipulation.user_input import DECODE_ERRORS

CHECKPOINT_FILE = "checkpoint.npz"
CONTEXTS_FILE = "contexts.f64"
CHECKPOINT_VERSION = 2


def atomic_savez(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """``np.savez`` of ``arrays`` to ``path``, atomically (manipulation/atomic.py)."""
    atomic_write(path, lambda f: np.savez(f, **arrays))


def contexts_path(checkpoint: Path) -> Path:
    """The contexts file beside a checkpoint file."""
    return Path(checkpoint).parent / CONTEXTS_FILE


def write_context(checkpoint: Path, index: int, row: np.ndarray) -> None:
    """Make ``row`` (float64) the contexts file's row ``index``, its last: the file is cut
    to the ``index`` rows before it (dropping what a kill left after them), the row is
    appended, flushed and fsynced."""
    data = np.ascontiguousarray(row, dtype=np.float64).tobytes()
    with open(contexts_path(checkpoint), "ab") as f:
        f.truncate(index * len(data))
        f.write(data)
        f.flush()
        os.fsync(f.fileno())


def read_checkpoint(path: Path) -> tuple[dict, dict[str, np.ndarray]]:
    """(metadata, {"contexts": the first t rows of the contexts file}) of a checkpoint."""
    try:
        with np.load(path, allow_pickle=False) as f:
            meta = json.loads(str(f["meta"]))
    except DECODE_ERRORS as err:
        raise BitesimError(f"{path}: not a readable online checkpoint ({err})") from None
    if meta.get("version") != CHECKPOINT_VERSION:
        version = meta.get("version")
        raise BitesimError(
            f"{path}: checkpoint version {version}, expected {CHECKPOINT_VERSION} (made by "
            "another version of bitesim: start the episode over with --overwrite)"
        )
    rows, dim = int(meta["t"]), int(meta["resources"]["dim"])
    side = contexts_path(path)
    size = side.stat().st_size if side.is_file() else 0
    if size < rows * dim * 8:
        raise BitesimError(
            f"{path}: inconsistent checkpoint ({side.name} holds {size // (dim * 8)} of the "
            f"{rows} steps' contexts)"
        )
    contexts = np.fromfile(side, dtype=np.float64, count=rows * dim).reshape(rows, dim)
    return meta, {"contexts": contexts}
