# The single entry point: `make run` starts the real thing, `make test` passes the whole suite.
# Both create .venv themselves and install what they need.

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: run test test-fast lint format bench chromium nginx clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(VENV)/.run-installed: pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e .
	touch $@

$(VENV)/.test-installed: pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e '.[dev,browser]'
	touch $@ $(VENV)/.run-installed

run: $(VENV)/.run-installed
	$(BIN)/insitu serve

chromium:
	@command -v chromium >/dev/null 2>&1 || { \
	  echo "installing Debian's chromium for the browser tests"; \
	  $(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y chromium \
	  || { $(SUDO) apt-get update && $(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y chromium; }; }

nginx:
	@command -v nginx >/dev/null 2>&1 || [ -x /usr/sbin/nginx ] || { \
	  echo "installing Debian's nginx for the proxy test"; \
	  $(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y nginx \
	  || { $(SUDO) apt-get update && $(SUDO) env DEBIAN_FRONTEND=noninteractive apt-get install -y nginx; }; }

lint: $(VENV)/.test-installed
	$(BIN)/ruff format --check app tests migrations
	$(BIN)/ruff check app tests migrations
	$(BIN)/mypy

format: $(VENV)/.test-installed
	$(BIN)/ruff format app tests migrations
	$(BIN)/ruff check --fix app tests migrations

# The suite runs in two phases (CONTRIBUTING.md): everything but the tests marked `alone` on
# $(WORKERS) pytest-xdist workers, a file to a worker at a time (a module's fixtures are made
# once), then the `alone` ones, which time something on the real clock, in a pytest of their
# own with no worker beside them. Both always run; either failing fails the target, and
# tests/tally.py adds their counts up in the last line.
WORKERS ?= 2
RESULTS := var/test-results

# $(call phases,SELECTION): both phases of the tests a -m SELECTION chooses (empty: all).
define phases
	@rm -rf $(RESULTS) && mkdir -p $(RESULTS)
	@status=0; \
	workers="$(if $(1),$(1) and )not alone"; alone="$(if $(1),$(1) and )alone"; \
	echo "== 1/2: pytest -n $(WORKERS) --dist loadfile -m '$$workers'"; \
	$(BIN)/pytest -n $(WORKERS) --dist loadfile -m "$$workers" \
	  --junitxml=$(RESULTS)/workers.xml || status=1; \
	echo "== 2/2: pytest -m '$$alone' (one at a time, nothing beside them)"; \
	$(BIN)/pytest -p no:xdist -m "$$alone" --junitxml=$(RESULTS)/alone.xml || status=1; \
	$(BIN)/python -m tests.tally $(RESULTS)/workers.xml $(RESULTS)/alone.xml || status=1; \
	exit $$status
endef

test: $(VENV)/.test-installed chromium nginx lint
	$(call phases,)

# The inner loop: everything but the tests marked slow (browsers, processes, long runs).
test-fast: $(VENV)/.test-installed
	$(call phases,not slow)

bench: $(VENV)/.run-installed
	$(BIN)/insitu bench learner
	$(BIN)/insitu bench --sessions 10 --seconds 30

clean:
	rm -rf $(VENV) var .pytest_cache .mypy_cache .ruff_cache
