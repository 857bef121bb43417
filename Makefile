# Bitesim: every target installs into .venv from the project's own files when needed.
# The two commands a newcomer needs: `make demo` (main job) and `make test` (the tests).

PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.bitesim-installed
# The suite runs on every core (pytest-xdist), one test file per worker at a time; the
# shipped bandit data is built first and the Ray tests run alone after (contention starved
# a local Ray cluster's GCS beside the network's training).
TEST_WORKERS ?= auto

.PHONY: install demo test lint format bench clean

$(STAMP): pyproject.toml constraints.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt -e ".[test,bench,ray]"
	touch $(STAMP)

# jemalloc makes the trial processes ~15% faster with bit-identical results
# (manipulation/allocator.py): Debian's package where it can be installed, else skipped.
install: $(STAMP)
	@$(PY) -c "from manipulation.allocator import jemalloc_library as f; raise SystemExit(f() is None)" \
	  || { [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null \
	  && (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libjemalloc2) \
	  >/dev/null 2>&1 || echo "make install: jemalloc not installed; trials use the system allocator"; }

demo: install
	$(VENV)/bin/bitesim demo

# Chromium renders the Meshcat replays in tests/test_replay.py (Debian's package; skipped
# with a message where it cannot be installed). Drake may only start its loopback Meshcat.
test: install
	@command -v chromium >/dev/null 2>&1 || { [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null \
	  && (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) \
	  >/dev/null 2>&1 || echo "make test: chromium not installed; the replay browser test will skip"; }
	$(PY) -c "from learning.shipped import ensure_bandit_data; ensure_bandit_data()"
	DRAKE_ALLOW_NETWORK=meshcat $(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile -m "not serial" --durations=15
	DRAKE_ALLOW_NETWORK=meshcat $(PY) -m pytest -q -m serial

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

format: $(STAMP)
	$(VENV)/bin/ruff format .
	$(VENV)/bin/ruff check --fix .

bench: $(STAMP)
	DRAKE_ALLOW_NETWORK=none $(PY) bench/bench_scene.py

clean:
	rm -rf $(VENV) build dist *.egg-info .pytest_cache .ruff_cache
