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

test: $(VENV)/.test-installed chromium nginx lint
	$(BIN)/pytest

# The inner loop: everything but the tests marked slow (browsers, processes, long runs).
test-fast: $(VENV)/.test-installed
	$(BIN)/pytest -m 'not slow'

bench: $(VENV)/.run-installed
	$(BIN)/insitu bench learner
	$(BIN)/insitu bench --sessions 10 --seconds 30

clean:
	rm -rf $(VENV) var .pytest_cache .mypy_cache .ruff_cache
