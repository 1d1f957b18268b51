# rolltrack: `make demo` and `make test` set everything up on a fresh machine.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
OUT    ?= out/demo
JOBS   ?= auto

.PHONY: demo test test-long lint bench bench-spin clean install

install: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev,storm]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/rolltrack demo --out $(OUT)

test: $(STAMP)
	$(PY) -m pytest -q -n $(JOBS) -m "not long"

test-long: $(STAMP)
	$(PY) -m pytest -q -n $(JOBS) -m long

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy

bench: $(STAMP)
	$(PY) -m bench

bench-spin: $(STAMP)
	$(PY) -m bench.spin.run
	$(PY) -m bench.spin.run --model loop

clean:
	rm -rf $(VENV) out .pytest_cache .mypy_cache .ruff_cache
