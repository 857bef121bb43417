"""jemalloc for the processes that run trials, where the machine has it.

Each plant step, Drake's hydroelastic contact builds and frees many small blocks (the
contact polygons, the SAP problem); under glibc's malloc about a tenth of a trial was spent
in the allocator. With jemalloc a trial took 0.78-0.87 of its time (the full grid 0.91, an
online step 0.89), with the same results bit for bit: records, events and images
(docs/benchmarks.md, "The trial on jemalloc").

An allocator is fixed when a process starts (``LD_PRELOAD``), so this applies to the
processes the package starts to run trials: the dataset and sweep pools' workers and the
online loop's simulation child, all forked from one forkserver, which the first of them
starts with :func:`trial_process_env` in its environment, and Ray's workers, through their
tasks' runtime environment. The process you launched keeps
the system allocator. ``BITESIM_ALLOCATOR=system`` turns it off; without the library
(Debian/Ubuntu: ``apt-get install libjemalloc2``; ``make install`` tries) trials run on
the system allocator, equally exact, only slower.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

from manipulation.errors import ConfigError

ALLOCATOR_ENV = "BITESIM_ALLOCATOR"
ALLOCATORS = ("jemalloc", "system")
LIBRARY_NAME = "libjemalloc.so.2"
# Where Debian, Ubuntu and Fedora put it (multiarch first).
LIBRARY_DIRS = (
    "/usr/lib/x86_64-linux-gnu",
    "/usr/lib/aarch64-linux-gnu",
    "/usr/lib64",
    "/usr/lib",
    "/usr/local/lib",
)


@functools.cache
def jemalloc_library() -> str | None:
    """The path of jemalloc's shared library on this machine, or None."""
    for directory in LIBRARY_DIRS:
        path = Path(directory) / LIBRARY_NAME
        if path.is_file():
            return str(path)
    return None


def chosen_allocator() -> str:
    """``BITESIM_ALLOCATOR`` (default jemalloc), checked."""
    choice = os.environ.get(ALLOCATOR_ENV, "jemalloc").strip().lower() or "jemalloc"
    if choice not in ALLOCATORS:
        raise ConfigError(ALLOCATOR_ENV, os.environ[ALLOCATOR_ENV], ALLOCATORS)
    return choice


def trial_process_env() -> dict[str, str]:
    """The environment variables a trial process is started with: ``LD_PRELOAD`` with
    jemalloc prepended, or nothing (system allocator chosen, no library, or already
    preloaded)."""
    library = jemalloc_library()
    if chosen_allocator() == "system" or library is None:
        return {}
    preload = os.environ.get("LD_PRELOAD", "")
    if library in preload.replace(":", " ").split():
        return {}
    return {"LD_PRELOAD": f"{library} {preload}".strip()}


def allocator_of(pid: int | None = None) -> str:
    """The allocator process ``pid`` (default this one) runs on: ``jemalloc`` or
    ``system``, from the libraries mapped into it."""
    maps = Path(f"/proc/{pid or 'self'}/maps")
    try:
        text = maps.read_text()
    except OSError:
        return "system"
    return "jemalloc" if "libjemalloc" in text else "system"
