# Every target sets up .venv itself on first use (python3, gcc and make are all it needs).
# `make test` also installs the Debian packages its tests drive when they are missing
# (see TOOLS); it needs root (or sudo) and Debian's apt for that.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
APT    := $(shell [ "$$(id -u)" = 0 ] && echo apt-get || echo sudo apt-get)

.PHONY: run test quick bench regen lint clean tools setup firmware-check

# The suite's set-up: the venv and the Debian packages at once (a fresh machine: 35.6 s,
# against 45.2 s one after the other); only these two, so that `make clean test` stays in order.
SETUP := $(MAKE) --no-print-directory --jobs=2 setup

# uv installs (resolving, fetching and unpacking in parallel): a cold install took 40 s with
# pip, 25 s with uv (2026-12-25, both from empty caches).  The packages' .pyc are written
# next, on every core, and must be: where PYTHONDONTWRITEBYTECODE is set, no later process
# writes one, and each would compile sympy from source.  Not those of the packages' own
# tests and benchmarks, which nothing imports (a quarter of the files: 11.9 s against
# 18.1 s for all of them, 16 s by uv's --compile-bytecode); a file that does not compile
# is left to its import, as pip and uv leave it.  uv's cache stays in the venv (its files
# are hard links of the venv's), so `make clean` removes all that the set-up wrote.
UV := uv==0.13.15
$(STAMP): pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -qq --disable-pip-version-check $(UV)
	UV_CACHE_DIR=$(VENV)/.uv-cache $(BIN)/uv pip install --quiet --python $(BIN)/python \
	  -e '.[dev]'
	@$(BIN)/python -m compileall -q -j 0 -x 'site-packages/.*/(tests?|benchmarks)/' \
	  "$$($(BIN)/python -c 'import sysconfig; print(sysconfig.get_path("purelib"))')" \
	  >/dev/null || true
	@touch $(STAMP)

# The project's own modules are byte-compiled before a run (up-to-date ones are skipped), as
# the installed packages were: where PYTHONDONTWRITEBYTECODE is set, each fresh process
# (the suite starts about fifty) would compile them again, 0.3 s of CPU each.
PYC := $(BIN)/python -m compileall -q -j 0 ehbfta derivation codegen validate

TOOLS := chromium:chromium+fonts-liberation cmake:cmake pkg-config:pkg-config g++:g++ \
         arm-none-eabi-gcc:gcc-arm-none-eabi qemu-system-arm:qemu-system-arm
# command:Debian packages (+ between them), for what the tests drive: the web viewer
# (chromium, and the fonts it recommends), the generated CMake package, its pkg-config file
# and its C++ consumer, the Cortex-M4 run (and newlib for it, found by its rdimon.specs).
# Not what they only recommend: about 2 GB that no test uses (the Arm C++ library, 1.6 GB;
# qemu's EFI firmware, network boot ROMs, GUI and block modules).

tools:          ## Debian packages the tests drive, installed when missing
	@missing=$$(for t in $(TOOLS); do command -v $${t%%:*} >/dev/null 2>&1 || echo $${t#*:} | tr + ' '; done; \
	  command -v arm-none-eabi-gcc >/dev/null 2>&1 && \
	  [ -f "$$(arm-none-eabi-gcc -print-file-name=rdimon.specs)" ] || echo libnewlib-arm-none-eabi); \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages the tests need: $$missing"; \
	  $(APT) update -qq && DEBIAN_FRONTEND=noninteractive \
	    $(APT) install -y -qq --no-install-recommends $$missing >/dev/null || { \
	    echo "could not install $$missing: install them (apt-get install $$missing)"; exit 1; }; \
	fi

setup: $(STAMP) tools  ## the venv and the Debian packages (make test and quick make it)
	@:

run: $(STAMP)   ## the main job on both presets (paper, actuator)
	@$(PYC)
	$(BIN)/ehbfta pipeline

test:  ## the whole test suite, one worker per core (a test file stays on one worker)
	@$(SETUP)
	@$(PYC)
	$(BIN)/python -m pytest -n auto --dist loadfile --no-loadscope-reorder

quick: ## the suite without the tests marked slow (the full pipeline, packaging, viewer)
	@$(SETUP)
	@$(PYC)
	$(BIN)/python -m pytest -n auto --dist loadfile --no-loadscope-reorder -m "not slow"

bench: $(STAMP) ## speed targets; writes bench/results.md
	$(BIN)/python bench/bench.py

firmware-check: $(STAMP) tools ## the float32 controller on an emulated Cortex-M4F vs the host
	$(BIN)/ehbfta firmware

regen: $(STAMP) ## rewrite generated/ from the paper model
	$(BIN)/ehbfta codegen --out generated

lint: $(STAMP)
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) out build *.egg-info
