# forcechains: the two main commands are `make run` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
RANKS  ?= 2
RUNS   ?= runs
SCENE  ?= inputs/punch-default.toml
RUN_DIR ?= $(RUNS)/$(basename $(notdir $(SCENE)))

.PHONY: setup test test-slow bench run paper paper-wb study factors seeds crosscheck clean

setup: $(STAMP)

# LIGGGHTS and YADE (the second and third engines) come from Debian's archive; installed where we are root.
$(STAMP): pyproject.toml setup.py $(wildcard analysis/lib/_kernels*.c analysis/lib/_kernels.h)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	$(BIN)/python -m analysis.lib.selftest
	@if ! command -v liggghts >/dev/null && [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
		(apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq liggghts >/dev/null) \
		|| echo "setup: liggghts not installed; its tests will skip"; fi
	@if [ ! -e /usr/bin/yade ] && [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
		(apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq yade >/dev/null) \
		|| echo "setup: yade not installed; its tests will skip"; fi
	touch $(STAMP)

test: setup
	$(BIN)/pytest -q

test-slow: setup
	$(BIN)/pytest -q -m slow

# One table against benchmarks/baseline.json (build/bench.md); make bench BENCH_ARGS=--save-baseline renews it.
bench: setup
	$(BIN)/python -m benchmarks.run $(BENCH_ARGS)

# simulate (resuming if the run folder holds a run), analyse, track and report one scene (forcechains.pipeline).
# make run SCENE=inputs/punch-tiny.toml runs another scene the same way.
run: setup
	$(BIN)/forcechains run $(SCENE) --out $(RUN_DIR) --ranks $(RANKS)

paper: setup
	$(BIN)/forcechains run inputs/punch-paper.toml --out $(RUNS)/punch-paper --ranks $(RANKS)

# The full-scale scene on the paper's own Walton-Braun law: LIGGGHTS on one rank (its hysteresis needs it).
paper-wb: setup
	$(BIN)/forcechains run inputs/punch-paper-wb.toml --engine liggghts --out $(RUNS)/punch-paper-wb --ranks 1

# Speed against accuracy on the default scene: about 30 core-minutes, resumable.
study: setup
	$(BIN)/forcechains study inputs/punch-default.toml --work $(RUNS)/study --out docs/study --workers $(RANKS)

# Which modelling choices move Section VI's numbers: 28 runs of the default scene, about 3 hours of one core, resumable.
factors: setup
	$(BIN)/forcechains study inputs/punch-default.toml --plan factors --work $(RUNS)/factors --out docs/paper-factors --workers $(RANKS)

crosscheck: setup
	$(BIN)/pytest -q tests/forcechains/test_crosscheck.py -m "slow or not slow"

clean:
	rm -rf $(VENV) build *.egg-info analysis/lib/_kernels*.so
