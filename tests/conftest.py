"""Shared test setup: no network for Drake, headless matplotlib."""

import os

# Any attempt by Drake to download a model package must fail loudly; only the loopback
# Meshcat server of the replay tests is allowed. (tests/test_offline.py checks "none".)
os.environ["DRAKE_ALLOW_NETWORK"] = "meshcat"
os.environ.setdefault("MPLBACKEND", "Agg")
