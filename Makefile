# hexagait: `make demo` and `make test` work on a fresh clone; both install first.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: install test test-slow demo bench lint study clean

install: $(STAMP)

# Re-install only when the project metadata changes (idempotent).
$(STAMP): pyproject.toml Makefile
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[dev,dask,ite]'
	touch $(STAMP)

test: install
	$(BIN)/python -m pytest -q

# Opt-in: the long experiments behind the issues' "done when" claims (about 10 minutes).
test-slow: install
	$(BIN)/python -m pytest -q -m slow

demo: install
	$(BIN)/hexagait adapt --leg 0 --seed 1 --out runs/demo

# The whole study of the thesis (about 15 minutes on 2 cores); --resume keeps finished runs,
# `rm -rf runs/study` starts afresh. Figures and Table 1 go to docs/figures.
study: install
	$(BIN)/hexagait experiment --out runs/study --resume
	$(BIN)/hexagait plot runs/study --out docs/figures
	$(BIN)/hexagait adapt --leg 0 --seed 1 --out runs/study-demo --no-plot
	$(BIN)/hexagait render runs/study-demo/log.csv --start 1 --end 5 --out docs/figures/walk-leg-lost.gif
	$(BIN)/hexagait render runs/study-demo/log.csv --start -3 --out docs/figures/walk-adapted.gif

bench: install
	$(BIN)/hexagait bench

lint: install
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

clean:
	rm -rf $(VENV) runs .pytest_cache
