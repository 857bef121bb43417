"""The one atomic-write helper: the target is the old file or the new one, never half."""

from __future__ import annotations

import pytest

from manipulation.atomic import TMP_PREFIX, atomic_write, atomic_write_text


def test_a_write_replaces_the_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "deep" / "out.txt"
    atomic_write_text(target, "first")
    atomic_write_text(target, "second")
    assert target.read_text() == "second"
    assert [p.name for p in target.parent.iterdir()] == ["out.txt"]


def test_a_failed_write_keeps_the_old_file_and_cleans_up(tmp_path):
    target = tmp_path / "out.bin"
    atomic_write(target, lambda f: f.write(b"old"))

    def half_then_fail(f):
        f.write(b"ne")
        raise KeyboardInterrupt  # an interrupt mid-write, like Ctrl-C

    with pytest.raises(KeyboardInterrupt):
        atomic_write(target, half_then_fail)
    assert target.read_bytes() == b"old"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(TMP_PREFIX)]


def _dead_pid() -> int:
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    return int(done.stdout)


def test_a_second_writer_is_refused_with_the_owners_pid(tmp_path):
    import os
    import socket
    import subprocess
    import sys

    from manipulation.atomic import DirectoryLock
    from manipulation.dataset.generate import generate_dataset
    from manipulation.dataset.grid import DatasetGrid
    from manipulation.errors import BitesimError

    owner = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (tmp_path / ".lock").write_text(f"{socket.gethostname()} {owner.pid}\n")
        with pytest.raises(BitesimError, match=f"pid {owner.pid}"):
            with DirectoryLock(tmp_path, "bitesim dataset"):
                pass
        grid = DatasetGrid(foods=("apple",), scenes=("isolated",), actions=("VS-0",), trials=1)
        with pytest.raises(BitesimError, match="being written by another bitesim dataset"):
            generate_dataset(tmp_path, grid, workers=1, progress=False)
        assert not (tmp_path / "parts").exists()  # refused before any trial
    finally:
        owner.kill()
        owner.wait()
    assert os.path.exists(tmp_path / ".lock")  # the refused runs left the owner's lock


def test_a_killed_writers_lock_and_temporaries_are_taken_over(tmp_path):
    import socket

    from manipulation.atomic import DirectoryLock

    (tmp_path / ".lock").write_text(f"{socket.gethostname()} {_dead_pid()}\n")
    orphan = tmp_path / "images" / f"{TMP_PREFIX}abc.npz"
    orphan.parent.mkdir()
    orphan.write_bytes(b"half a shard")
    kept = tmp_path / "images" / "isolated__apple.npz"
    kept.write_bytes(b"a shard")
    with DirectoryLock(tmp_path, "bitesim dataset"):
        assert not orphan.exists() and kept.exists()
        assert (tmp_path / ".lock").read_text().split()[1] != ""
    assert not (tmp_path / ".lock").exists()
