# hexagait: `make demo` and `make test` work on a fresh clone; both install first.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: install test test-slow demo bench lint study clean

install: $(STAMP)

# Re-install only when the project metadata changes (idempotent).
$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[dev,dask]'
	touch $(STAMP)

test: install
	$(BIN)/python -m pytest -q

test-slow: install
	$(BIN)/python -m pytest -q -m slow

demo: install
	@for g in tripod ripple wave; do \
	  $(BIN)/hexagait score --gait $$g --out runs/demo/$$g-intact && \
	  $(BIN)/hexagait score --gait $$g --leg 0 --out runs/demo/$$g-leg0 || exit 1; \
	done

bench: install
	$(BIN)/hexagait bench

lint: install
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

clean:
	rm -rf $(VENV) runs .pytest_cache
