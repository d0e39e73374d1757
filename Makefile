# Every target sets up .venv itself on first use (python3, gcc and make are all it needs).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: run test bench regen lint clean

$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -e '.[dev]'
	@touch $(STAMP)

run: $(STAMP)   ## the main job on the paper defaults
	$(BIN)/ehbfta pipeline

test: $(STAMP)  ## the whole test suite
	$(BIN)/python -m pytest

bench: $(STAMP) ## speed targets; writes bench/results.md
	$(BIN)/python bench/bench.py

regen: $(STAMP) ## rewrite generated/ from the paper model
	$(BIN)/ehbfta codegen --out generated

lint: $(STAMP)
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) out build *.egg-info
