# forcechains: the two main commands are `make run` and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
RANKS  ?= 2
RUNS   ?= runs
SCENE  ?= inputs/punch-default.toml
RUN_DIR ?= $(RUNS)/$(basename $(notdir $(SCENE)))

.PHONY: setup test test-slow bench run paper paper-wb paper-fast study factors seeds crosscheck docs docs-linkcheck clean

setup: $(STAMP)

# LIGGGHTS and YADE (the second and third engines) come from Debian's archive; installed where we are root.
$(STAMP): pyproject.toml setup.py $(wildcard analysis/lib/_kernels*.c analysis/lib/_kernels.h)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test,docs]'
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

# The full-scale scene by the fast protocol (settled to 5e-9 J per disk, the punch at 4x: docs/paper-run-fast/).
paper-fast: setup
	$(BIN)/forcechains run inputs/punch-paper-fast.toml --out $(RUNS)/punch-paper-fast --ranks $(RANKS)

# The full-scale scene on the paper's own Walton-Braun law: LIGGGHTS on one rank (its hysteresis needs it).
paper-wb: setup
	$(BIN)/forcechains run inputs/punch-paper-wb.toml --engine liggghts --out $(RUNS)/punch-paper-wb --ranks 1

# Speed against accuracy on the default scene: 25.7 minutes of wall time on 2 cores (two one-core runs at a
# time; docs/study/README.md), resumable.
study: setup
	$(BIN)/forcechains study inputs/punch-default.toml --work $(RUNS)/study --out docs/study --workers $(RANKS)

# Which modelling choices move Section VI's numbers: 28 runs of the default scene, about 3 hours of one core, resumable.
factors: setup
	$(BIN)/forcechains study inputs/punch-default.toml --plan factors --work $(RUNS)/factors --out docs/paper-factors --workers $(RANKS)

# docs/default-seeds: three fill seeds of the default scene on $(RANKS) ranks, each analysed, one report.
seeds: setup
	$(BIN)/mpiexec -n $(RANKS) $(BIN)/forcechains simulate $(SCENE) --out $(RUNS)/default-seeds --seeds 3
	for s in 1 2 3; do $(BIN)/forcechains analyze $(RUNS)/default-seeds/seed-$$s || exit 1; done
	$(BIN)/forcechains report $(RUNS)/default-seeds/seed-1 $(RUNS)/default-seeds/seed-2 \
		$(RUNS)/default-seeds/seed-3 --out docs/default-seeds

crosscheck: setup
	$(BIN)/pytest -q tests/forcechains/test_crosscheck.py -m "slow or not slow"

# The documentation site (docs/, Sphinx) into build/docs/html; warnings are errors. Needs no network.
docs: setup
	$(BIN)/sphinx-build -W --keep-going -b html docs build/docs/html

# The site's internal links (external ones are skipped: conf.py's linkcheck_ignore).
docs-linkcheck: setup
	$(BIN)/sphinx-build -W --keep-going -b linkcheck docs build/docs/linkcheck

clean:
	rm -rf $(VENV) build *.egg-info analysis/lib/_kernels*.so docs/api/generated docs/auto_tutorials docs/sg_execution_times.rst
