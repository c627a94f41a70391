# The two commands: `make demo` and `make test`. Both create the virtual
# environment on first use, so a fresh clone needs nothing but Python >= 3.11.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= out/learn

.PHONY: demo test lint typecheck unit bench bench-sweep-batch bench-commands bench-learning bench-tuners bench-league bench-variants bench-cases bench-cases-horizon bench-momentum-steps bench-barn bench-noise bench-realism bench-sweep bench-traps bench-policy reproduce clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

# Does SINS learn? 8 independent learners x 30 trials on one world (a one-cell sweep; a
# rerun resumes, i.e. only analyses again), then the learning curve over those learners.
demo: $(STAMP)
	MPLBACKEND=Agg $(BIN)/sins sweep experiments/learn.yaml --out $(OUT)
	MPLBACKEND=Agg $(BIN)/sins analyze $(OUT)
	@echo "Learning curve (median of the 8 learners, interquartile bars): $(OUT)/report/learning_curve.png"
	@echo "Report: $(OUT)/report/report.md; per-trial results: $(OUT)/trials.csv"

lint: $(STAMP)
	$(BIN)/ruff check sins tests benchmarks examples

typecheck: $(STAMP)
	$(BIN)/mypy

unit: $(STAMP)
	MPLBACKEND=Agg $(BIN)/pytest

test: lint typecheck unit

bench: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m benchmarks.run --out benchmarks/results.md

# The batched engine through sins sweep: --batch 1 against the default → benchmarks/sweep-batch.md.
bench-sweep-batch: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m benchmarks.bench_sweep_batch --out benchmarks/sweep-batch.md

# The README's commands as a user runs them (wall times, cold and warm) → benchmarks/commands.md.
bench-commands: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m benchmarks.commands --out benchmarks/commands.md

bench-learning: $(STAMP)
	MPLBACKEND=Agg $(BIN)/sins sweep experiments/study1.yaml --out out/study1-default
	MPLBACKEND=Agg $(BIN)/sins analyze out/study1-default
	MPLBACKEND=Agg $(BIN)/sins sweep experiments/study1-paper.yaml --out out/study1-paper
	MPLBACKEND=Agg $(BIN)/sins analyze out/study1-paper
	MPLBACKEND=Agg $(BIN)/python -m benchmarks.study1
	MPLBACKEND=Agg $(BIN)/python -m benchmarks.learning --out benchmarks/learning.md

# The black-box tuners from a deliberately bad setting (issue 28) → benchmarks/tuners.md.
bench-tuners: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m benchmarks.tuners --out benchmarks/tuners.md

# The league (issue 28): --quick timed, then the whole league (resumable) → benchmarks/league.md.
bench-league: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m benchmarks.league --out benchmarks/league.md

bench-variants: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m benchmarks.variants --out benchmarks/variants.md

bench-cases: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m benchmarks.cases --out benchmarks/cases.md

# Section 3b of the cases' study alone: how far a judge of an interval's gains must look.
bench-cases-horizon: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m benchmarks.cases --part horizon --out benchmarks/cases-horizon.md

# Issue 29: Learning Momentum's step inside the cases (learner.momentum), development then judging worlds.
bench-momentum-steps: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m benchmarks.momentum_steps --out benchmarks/momentum-steps.md

# BARN (issue 29): does experience lower success? Needs the challenge's worlds: BARN=DIR.
bench-barn: $(STAMP)
	@test -n "$(BARN)" || { echo "give the folder of BARN's world_N.world files: make bench-barn BARN=DIR"; exit 2; }
	MPLBACKEND=Agg $(BIN)/python -m benchmarks.barn --barn "$(BARN)" --report benchmarks/barn.md

bench-noise: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m benchmarks.noise --out benchmarks/noise.md

bench-realism: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m benchmarks.realism --out benchmarks/realism.md

bench-sweep: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m benchmarks.run --only bench_sweep --out benchmarks/sweep.md

# Trap worlds (issue 17): resumable sweeps in out/bench-traps, then the report and figure.
bench-traps: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m benchmarks.traps --report benchmarks/traps.md

# The offline learners (issue 28): tuned and policy trained on 3 clutter-15 % development
# worlds (each within 10 min of CPU), judged on 4 unseen ones → benchmarks/policy.md.
bench-policy: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m benchmarks.bench_policy --out benchmarks/policy.md

# Every study of the paper's section 5 (resumable: rerun after an interruption), then the
# report and its figures copied to docs/ (docs/reproduction.md, docs/reproduction/*.png).
REPRO ?= out/reproduction
reproduce: $(STAMP)
	MPLBACKEND=Agg $(BIN)/sins reproduce --out $(REPRO)
	rm -rf docs/reproduction
	cp -r $(REPRO)/reproduction docs/reproduction
	cp $(REPRO)/reproduction.md docs/reproduction.md

clean:
	rm -rf $(VENV) out .pytest_cache .mypy_cache .ruff_cache
