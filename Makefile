# Two commands: `make demo` (the main job) and `make test` (the suite). Both set up .venv
# first; the set-up is idempotent (a stamp file, redone when a requirements file changes).
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.fws-installed
export FASTRTPS_DEFAULT_PROFILES_FILE ?= $(CURDIR)/config/fastdds_loopback.xml
export MPLBACKEND := Agg

.PHONY: setup demo test test-fast lint bench bench-quick clean

setup: $(STAMP)

$(STAMP): requirements.txt requirements-dev.txt setup.py
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check -r requirements-dev.txt
	$(PY) -m pip install -q --disable-pip-version-check --no-deps -e .
	@touch $(STAMP)

demo: $(STAMP)
	$(PY) -m fws_planner.demo --out out

test: $(STAMP)
	$(PY) -m ruff check .
	$(VENV)/bin/lint-imports
	$(PY) -m pytest

# The library without ROS processes or slow tests (a minute or two): for quick iterations.
test-fast: $(STAMP)
	$(PY) -m ruff check .
	$(VENV)/bin/lint-imports
	$(PY) -m pytest -m "not ros and not slow"

lint: $(STAMP)
	$(PY) -m ruff check .
	$(VENV)/bin/lint-imports

bench: $(STAMP)
	$(PY) -m fws_planner bench --json out/bench.json

bench-quick: $(STAMP)
	$(PY) -m fws_planner bench --quick --json out/bench-quick.json

clean:
	rm -rf out .pytest_cache .ruff_cache
