# Two commands on a fresh machine: `make run` and `make test` (README, Quick start).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp

.PHONY: run test fmus check bench studies clean

# Create the virtual environment when there is none; reinstall when the
# project's dependencies change.
$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[test,campaign,hosts]'
	@touch $(STAMP)

fmus: $(STAMP)
	$(BIN)/python build_fmus.py

check: fmus
	$(BIN)/python build_fmus.py --check

run: fmus
	$(BIN)/seasquirt run

test: check
	$(BIN)/python -m pytest

bench: fmus
	$(BIN)/python -m benchmarks

studies: fmus
	$(BIN)/seasquirt study all
	$(BIN)/seasquirt beyond

clean:
	rm -rf build results .pytest_cache
