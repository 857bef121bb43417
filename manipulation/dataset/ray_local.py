"""A private single-node Ray cluster for tests and benchmarks (its own port and token)."""

from __future__ import annotations

import os
import secrets
import socket
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from manipulation.errors import BitesimError


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextmanager
def local_ray_cluster(num_cpus: int = 2, token: str | None = None) -> Iterator[tuple[str, dict]]:
    """Start ``ray start --head`` with ``num_cpus`` CPUs; yield (address, environment).

    Ray >= 2.61 authenticates every cluster with a token: the cluster gets a fresh one, and
    the yielded environment (os.environ plus RAY_AUTH_TOKEN) is what a client needs to
    connect. Pass the same ``token`` to clusters started one after another in one process:
    Ray's client keeps the first token it read. The cluster is stopped on exit (``ray
    stop`` stops every Ray process of this machine's user: do not use this next to a
    cluster you want to keep).
    """
    ray_cli = Path(sys.executable).with_name("ray")
    if not ray_cli.exists():
        raise BitesimError("the ray command is not installed: pip install -e '.[ray]'")
    port = _free_port()
    env = {**os.environ, "RAY_AUTH_TOKEN": token or secrets.token_hex(32)}
    start = [str(ray_cli), "start", "--head", f"--num-cpus={num_cpus}", f"--port={port}"]
    start += ["--include-dashboard=false", "--disable-usage-stats"]
    subprocess.run(start, env=env, check=True, capture_output=True, timeout=300)
    try:
        yield f"127.0.0.1:{port}", env
    finally:
        subprocess.run([str(ray_cli), "stop", "--force"], env=env, capture_output=True, timeout=300)
