# sleigh: `make` sets everything up and runs the main job; `make test` runs the tests.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
SLEIGH := $(VENV)/bin/sleigh
STAMP  := $(VENV)/.installed

.PHONY: all install generate search check-generated check-search test test-slow lint \
	bench-derive bench-invariants bench-generate bench bench-analyses bench-compile bench-chart bench-optimize bench-continue clean paper

# generate = derive, verify the claims, emit code and reports (never the search);
# search = the explicit step that stores generated/<law>/search.json for REPORT.md
# generate exits 1 when a claim lacks the status its law file expects; verify with no law
# named checks every shipped law in derive/laws/ (a new law is never left out)
all: $(STAMP)
	$(SLEIGH) generate
	$(SLEIGH) invariants --report
	$(SLEIGH) generate --check
	$(SLEIGH) invariants --report --check
	@echo
	$(SLEIGH) derive transverse
	@echo
	$(SLEIGH) laws
	@echo
	$(SLEIGH) verify --summary
	@echo
	$(SLEIGH) verify transverse
	@echo
	@$(SLEIGH) reproduce --quick --out build/paper-quick; rc=$$?; echo; \
	echo "the paper reproduced (quick): build/paper-quick/index.html (and REPORT.md, results.json)"; \
	exit $$rc

# the full reproduction of the paper: every figure, number and erratum in one report
paper: $(STAMP)
	@$(SLEIGH) reproduce --out build/paper --jobs 2; rc=$$?; echo; \
	echo "the paper reproduced: build/paper/index.html (and REPORT.md, results.json)"; \
	exit $$rc

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[all]'
	touch $(STAMP)

generate: $(STAMP)
	$(SLEIGH) generate

check-generated: $(STAMP)
	$(SLEIGH) generate --check

# the search for every shipped law whose stored result is missing or stale
search: $(STAMP)
	$(SLEIGH) invariants --report

check-search: $(STAMP)
	$(SLEIGH) invariants --report --check

# one pytest-xdist worker per core; a test that is free lets its worker take the next
# (worksteal): the suite's durations are uneven, from milliseconds to a minute
test: $(STAMP)
	$(PY) -m pytest -n auto --dist worksteal

test-slow: $(STAMP)
	$(PY) -m pytest -n auto --dist worksteal -m slow

lint: $(STAMP)
	$(VENV)/bin/ruff check derive sleigh tests benchmarks

bench-derive: $(STAMP)
	$(PY) benchmarks/bench_derive.py
	$(PY) benchmarks/bench_asymptotics.py

bench-invariants: $(STAMP)
	$(PY) benchmarks/bench_invariants.py

bench-generate: $(STAMP)
	$(PY) benchmarks/bench_generate.py

# the peers (pyproject's extra "peers": numba, jitcode, jax, diffrax); one that does not
# install is named by the benchmark, which runs without it
bench: $(STAMP)
	-$(PY) -m pip install --quiet 'numba>=0.60' 'jitcode==1.7.3' 'jitcxde_common==1.5.6'
	-$(PY) -m pip install --quiet 'jax>=0.4.30' 'diffrax>=0.6'
	$(PY) benchmarks/bench_lyapunov.py

bench-analyses: $(STAMP)
	$(PY) benchmarks/bench_analyses.py

# the first build of a law's compiled period map: gcc time and kernel time for sleigh's
# flags against plain -O3 and -O2
bench-compile: $(STAMP)
	$(PY) benchmarks/bench_compile.py

# the chart of the paper's panel (e), 200 x 200 cells x 1200 periods: serial, LocalCluster,
# jitcode_lyap per cell (extrapolated); the cost per cell at 50^2, 100^2, 200^2
bench-chart: $(STAMP)
	$(PY) benchmarks/bench_chart.py --png docs/chart.png

# the fastest gait of reaction_wheel over (Omega, b, A <= 45): IPOPT (sleigh.optimize_gait)
# against scipy Nelder-Mead and differential_evolution on a simulate-based objective; the
# manoeuvre circle -> straight line: IPOPT (sleigh.optimize_steer) against scipy SLSQP
bench-optimize: $(STAMP)
	$(PY) benchmarks/bench_optimize.py
	$(PY) benchmarks/bench_steer.py

# fig55's fixed point continued in alpha with detection: sleigh against pycont-lite and
# scipy fsolve stepping on the same period map (docs/continuation.md)
bench-continue: $(STAMP)
	-$(PY) -m pip install --quiet 'pycont-lite>=0.6'
	$(PY) benchmarks/bench_continue.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .ruff_cache .hypothesis
