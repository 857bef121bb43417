"""Shared test setup: no network for Drake, headless matplotlib, one BLAS thread."""

import os

# Any attempt by Drake to download a model package must fail loudly; only the loopback
# Meshcat server of the replay tests is allowed. (tests/test_offline.py checks "none".)
os.environ["DRAKE_ALLOW_NETWORK"] = "meshcat"
os.environ.setdefault("MPLBACKEND", "Agg")

from manipulation.pools import one_blas_thread  # noqa: E402

# Each pytest-xdist worker runs trials on one core; OpenBLAS's idle threads would spin on
# the other worker's (manipulation/pools.py).
one_blas_thread()
