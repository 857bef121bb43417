"""The probe patches recorded in docs/benchmarks.md stay reproducible.

Every ``bench/probes/*.patch`` applies to this tree, unless its header says what it applies
to instead: ``Applies to <commit>`` (checked against that commit's tree, in an index of its
own) or ``Apply after`` another step (a probe stacked on a tree rewrite; not checked here).
"""

import os
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PATCHES = sorted((ROOT / "bench" / "probes").glob("*.patch"))
IN_GIT = (ROOT / ".git").exists()


def _git(*args, env=None):
    return subprocess.run(
        ["git", *args], cwd=ROOT, capture_output=True, text=True, env=env, check=False
    )


def test_the_probes_directory_has_patches():
    assert len(PATCHES) >= 5


@pytest.mark.skipif(not IN_GIT, reason="needs the project's git history")
@pytest.mark.parametrize("patch", PATCHES, ids=lambda p: p.name)
def test_a_probe_patch_applies_where_it_says(patch, tmp_path):
    header = patch.read_text().split("diff --git", 1)[0]
    if "Apply after" in header:
        pytest.skip("stacked on a tree rewrite its header names")
    named = re.search(r"Applies to ([0-9a-f]{7,40})", header)
    if named is None:
        result = _git("apply", "--check", str(patch))
    else:
        index = tmp_path / "index"
        env = {**os.environ, "GIT_INDEX_FILE": str(index)}
        read = _git("read-tree", named.group(1), env=env)
        assert read.returncode == 0, read.stderr
        result = _git("apply", "--cached", "--check", str(patch), env=env)
    assert result.returncode == 0, f"{patch.name}: {result.stderr.strip()}"
