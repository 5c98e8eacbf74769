# Two commands on a fresh machine: `make demo` and `make test` (each creates .venv).
PY ?= python3
VENV := .venv
PIP := $(VENV)/bin/pip
BIN := $(VENV)/bin

EXTRAS := dev,accel,env,sb3,ray,supersuit,rllib,torchrl,browser,ros

.PHONY: demo accel paper policy policy-turn-taking test test-slow test-compiled bench mutation mutation-rl planted-faults lint lock clean

# Everything comes from constraints.txt, the full lock (`make lock` writes it): pip itself, the
# build backend (installed first, so the editable build uses the pinned one, not a fresh download),
# torch (the CPU wheel), then the package with its extras.
$(VENV)/.installed: pyproject.toml constraints.txt
	$(PY) -m venv $(VENV)
	$(PIP) install -q -c constraints.txt pip
	$(PIP) install -q -c constraints.txt torch hatchling editables
	$(PIP) install -q -c constraints.txt --no-build-isolation -e '.[$(EXTRAS)]'
	touch $@

# The optional compiled accelerator (docs/performance.md): the hot modules built with mypyc
# beside their sources, rebuilt when one of them changes. Without a C compiler it builds nothing
# and cohortsim runs as pure Python, with the same results; COHORTSIM_PURE=1 runs the source.
ACCEL := cohortsim/_accel.json
$(ACCEL): $(VENV)/.installed tools/build_accel.py cohortsim/core/accel.py cohortsim/schedulers/cost.py $(wildcard cohortsim/models/*.py cohortsim/kernel/*.py cohortsim/protocol/*.py)
	$(BIN)/python tools/build_accel.py

accel: $(ACCEL)  ## compile the hot modules with mypyc (about 2 minutes; needs a C compiler; same results, 2-3x faster)

demo: $(VENV)/.installed $(ACCEL)  ## install, then compare the schedulers on the paper scenario (table + figures)
	$(BIN)/cohortsim compare paper-3robots --seeds 3 --out results/paper-3robots

paper: $(VENV)/.installed $(ACCEL)  ## the paper's whole evaluation: four scenarios, three seeds, all figures
	for s in paper-3robots paper-4devices paper-spot-offline paper-yolo-stress; do \
	  $(BIN)/cohortsim compare $$s --seeds 3 --out results/$$s || exit 1; done
	$(BIN)/python benchmarks/paper_tables.py results

policy: $(VENV)/.installed $(ACCEL)  ## retrain the shipped RL policy (Phases A, B, C; about 20 minutes on 2 cores)
	$(BIN)/cohortsim train paper-3robots --updates 300 --seed 0 --out policies/cohort-paper --force

policy-turn-taking: $(VENV)/.installed $(ACCEL)  ## a what-if policy that sees the clock, started from the turn-taking plugin's decisions (about 10 minutes)
	mkdir -p results
	cd examples/plugins && ../../$(BIN)/cohortsim collect paper-3robots --scheduler time_sharing:TimeSharing \
	  -o max_queue=8 -o follow_input=true --seeds 2 --duration 600 --out ../../results/turn-taking.npz
	$(BIN)/cohortsim train paper-3robots --dataset results/turn-taking.npz --clock-period 90 --bc-epochs 100 \
	  --updates 300 --actor-lr 3e-5 --entropy 0 --seed 0 --out policies/turn-taking --force

test: $(VENV)/.installed $(ACCEL)  ## install, then run the default test suite (slow runs excluded) on 2 workers
	$(BIN)/python -m pytest -q -n 2 --dist loadfile

test-slow: $(VENV)/.installed $(ACCEL)  ## the long runs: tutorials, paper-length checks, RL learning, a Ctrl-C
	$(BIN)/python -m pytest -q -n 2 --dist load -m slow

test-compiled: $(VENV)/.installed $(ACCEL)  ## the default suite on the compiled build, less the tests that hand the models stand-ins
	COHORTSIM_PURE=0 $(BIN)/python -m pytest -q -n 2 --dist loadfile -m 'not slow and not source_only'

bench: $(VENV)/.installed $(ACCEL)  ## stages per wall second vs a bare SimPy loop; env steps per second
	$(BIN)/python benchmarks/bench_kernel.py --memory --rl
	$(BIN)/python benchmarks/bench_env.py

mutation: $(VENV)/.installed  ## mutation testing of everything that runs without torch (docs/testing.md)
	$(PIP) install -q -c constraints.txt -e '.[mutation]'
	rm -rf mutants
	# mutmut 3.8.1's test-to-function mapping (its first phase) now and then crashes CPython 3.11 in
	# contextvars (a segfault or a LookupError); nothing is half-done then, so it is simply retried
	start=$$(date +%s); for i in 1 2 3; do $(BIN)/mutmut run --max-children 2 && break; done; rc=$$?; \
	  echo "mutation run: $$(( $$(date +%s) - start )) s, from the first phase to the last mutant"; exit $$rc
	$(BIN)/mutmut export-cicd-stats
	$(BIN)/python -c "import json; s = json.load(open('mutants/mutmut-cicd-stats.json')); \
	  k = s['killed'] + s['timeout']; n = s['total'] - s['skipped']; print(f'killed {k} of {n}: {100 * k / n:.1f} %')"
	$(BIN)/python tools/mutation_survivors.py --mutants mutants --out docs/mutation-survivors.md

mutation-rl: $(VENV)/.installed  ## plant faults in the torch code (rl), one at a time; each must fail its tests
	$(BIN)/python tools/planted_faults.py --package rl --control

planted-faults: $(VENV)/.installed  ## every planted fault (rl, and those once missed elsewhere)
	$(BIN)/python tools/planted_faults.py --control

lint: $(VENV)/.installed
	$(BIN)/ruff check .

LOCK_VENV := .venv-lock
lock:  ## re-resolve every dependency (pyproject.toml, under constraints.in's pins) into constraints.txt
	rm -rf $(LOCK_VENV)
	$(PY) -m venv $(LOCK_VENV)
	$(LOCK_VENV)/bin/pip install -q --upgrade pip
	$(LOCK_VENV)/bin/pip install -q -c constraints.in torch hatchling editables
	$(LOCK_VENV)/bin/pip install -q -c constraints.in --no-build-isolation -e '.[$(EXTRAS),mutation]'
	{ echo "# The full lock: every package the Makefile installs, transitive ones, pip and the build"; \
	  echo "# backend included. Written by \`make lock\` on Python $$($(LOCK_VENV)/bin/python -c 'import platform; print(platform.python_version(), platform.machine())'); do not edit:"; \
	  echo "# change pyproject.toml or constraints.in (the hand-picked pins) and run \`make lock\`."; \
	  $(LOCK_VENV)/bin/pip freeze --all --exclude-editable | sed 's/^torch==\([0-9.]*\)+cpu$$/torch==\1/'; \
	} > constraints.txt.tmp
	mv constraints.txt.tmp constraints.txt
	rm -rf $(LOCK_VENV)
	@echo "wrote constraints.txt ($$(grep -vc '^#' constraints.txt) pins); git diff constraints.txt shows what moved"

clean:
	-$(BIN)/python tools/build_accel.py --clean
	rm -rf $(VENV) $(LOCK_VENV) results .pytest_cache .hypothesis
