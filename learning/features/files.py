"""The trained network's files, without torch: the metadata beside a weights file, and a
file's digest (what a process that never runs the network reads of it)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from manipulation.errors import BitesimError


def metadata_path(weights: Path) -> Path:
    """The metadata file beside a weights file: ``X.pt`` -> ``X.json``."""
    return Path(weights).with_suffix(".json")


def read_metadata(weights: Path) -> dict:
    """A weights file's metadata, checked for what is read before the network loads: both
    files present, a ``config`` with a positive ``dim``, ``image_size`` and ``threads``."""
    meta_path = metadata_path(weights)
    for p in (Path(weights), meta_path):
        if not p.is_file():
            raise BitesimError(f"no such file: {p} (weights need their .json metadata beside)")
    try:
        meta = json.loads(meta_path.read_text())
        config = meta["config"]
        if not all(int(config[k]) > 0 for k in ("dim", "image_size", "threads")):
            raise ValueError("dim, image_size and threads must be positive")
    except (ValueError, KeyError, TypeError) as err:
        raise BitesimError(f"{meta_path}: not a feature-network metadata file ({err})") from err
    return meta


def file_sha256(path: Path, chunk: int = 1 << 20) -> str:
    """A file's SHA-256 (hex), read in chunks."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        while block := f.read(chunk):
            digest.update(block)
    return digest.hexdigest()
