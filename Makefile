# Two commands a newcomer needs: `make demo` and `make test` (`make test-fast`: all but the slow tests).
# Each creates .venv and installs the project into it when needed.
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

WEB_STAMP := web/node_modules/.installed

.PHONY: demo test test-fast lint clean web

$(STAMP): pyproject.toml
	@command -v $(PYTHON) >/dev/null 2>&1 || { echo "error: $(PYTHON) not found (Python 3.11 or newer is required; set PYTHON=...)"; exit 1; }
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

# The live map's front end (three.js) and the tests' headless Chromium, from the npm registry
# (web/package.json, versions pinned by web/package-lock.json). Without npm or the registry the
# browser tests skip and say why; `--web` says what to install.
$(WEB_STAMP): web/package.json web/package-lock.json
	@command -v npm >/dev/null 2>&1 || { echo "warning: npm not found: the --web page and its browser tests need Node.js 20+ and npm"; exit 0; }
	cd web && npm ci --no-audit --no-fund && touch node_modules/.installed || echo "warning: npm ci failed (no registry?): the --web page and its browser tests are not installed"

web: $(WEB_STAMP)

# the vehicle's numba kernels compiled once (about 30 s on a fresh checkout, 1 s after), not by
# every sitl process at its own start (sitl/warmup.py)
demo: $(STAMP) $(WEB_STAMP)
	$(BIN)/python -m sitl.warmup
	$(BIN)/gcs demo

test: $(STAMP) $(WEB_STAMP)
	$(BIN)/python -m sitl.warmup
	$(BIN)/python -m pytest -q -n 2 --dist loadfile --reruns 1

# everything but the tests marked slow (real clients, Dask campaigns, whole flights, browsers)
test-fast: $(STAMP)
	$(BIN)/python -m sitl.warmup
	$(BIN)/python -m pytest -q -n 2 -m "not slow"

lint: $(STAMP)
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) out web/node_modules
