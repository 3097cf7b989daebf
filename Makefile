# The two commands of the README: `make study` (the main job) and `make test`.
# Each creates a local virtual environment in .venv and installs what it needs.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: study check test lint bench clean skills images examples docs docs-check sensitivity \
	record-study record-evaluation record-bench

# Each stage says what it does and how long it took (seconds since the epoch: POSIX sh).
# The study installs the core dependencies and the `study` extra only ($(STUDY_STAMP));
# `make test` and the maintainers' targets install the `dev` extra, everything ($(STAMP)).
STUDY_STAMP := $(VENV)/.installed-study

$(BIN)/python:
	@echo "== creating the environment in $(VENV)"; t=$$(date +%s); \
	$(PYTHON) -m venv $(VENV) && $(BIN)/python -m pip install --upgrade pip && \
	echo "   done ($$(( $$(date +%s) - t )) s)"

$(STUDY_STAMP): pyproject.toml | $(BIN)/python
	@echo "== installing lfdassist with the study's dependencies: pip install -e '.[study]'"; \
	t=$$(date +%s); $(BIN)/python -m pip install --progress-bar on -e '.[study]' && \
	echo "   done ($$(( $$(date +%s) - t )) s)"
	@touch $(STUDY_STAMP)

$(STAMP): pyproject.toml | $(BIN)/python
	@echo "== installing lfdassist with every extra and the tools: pip install -e '.[dev]'"; \
	t=$$(date +%s); $(BIN)/python -m pip install --progress-bar on -e '.[dev]' && \
	echo "   done ($$(( $$(date +%s) - t )) s)"
	@touch $(STAMP) $(STUDY_STAMP)

study: $(STUDY_STAMP)
	@echo "== the study: lfdassist study --out study-results --overwrite"; t=$$(date +%s); \
	$(BIN)/lfdassist study --out study-results --overwrite && \
	echo "   done ($$(( $$(date +%s) - t )) s): study-results/report.md" && \
	echo "== lfdassist is $(BIN)/lfdassist; to put it on PATH: source $(BIN)/activate"

# The test tiers (README, "Tests"). `make check`: lint, types and the quick tests (those
# marked neither `slow` nor `realtime`). `make test` (what CI runs): every test, all but
# the `realtime` ones on two pytest-xdist workers, a test file to a worker (its module
# fixtures once: a Ray cluster, a doc file's interpreter), the heaviest files first (in
# the collection's order, which tests/conftest.py sorts: --no-loadscope-reorder), while
# the controller loads or compiles the kernels once beside them; then the `realtime` ones
# (they assert wall-clock bounds) alone. Two workers pay where the run has the 2 cores, as
# CI's has: six of the heaviest files took 100 s on two against 159 s on one (run at nice
# -10 beside other jobs), and nothing beside jobs that held the cores (290 s against 277
# at the same priority). SIGTERM or Ctrl-C stops either, leaving no process behind
# (tests/conftest.py): each line `exec`s its command, so that make's SIGTERM reaches it
# (the shell would die and leave it running).
PYTEST := $(BIN)/python -m pytest -q
XDIST := -n 2 --dist loadfile --no-loadscope-reorder

check: $(STAMP)
	exec $(BIN)/ruff check src tests benchmarks
	exec $(BIN)/ruff format --check src tests benchmarks
	exec $(BIN)/mypy
	exec $(PYTEST) -m "not slow and not realtime"

test: $(STAMP)
	exec $(BIN)/ruff check src tests benchmarks
	exec $(BIN)/ruff format --check src tests benchmarks
	exec $(BIN)/mypy
	exec $(PYTEST) $(XDIST) -m "not realtime"
	exec $(PYTEST) -m realtime

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy

bench: $(STAMP)
	$(BIN)/python benchmarks/lasa_reproduction.py
	$(BIN)/python benchmarks/generalisation.py
	$(BIN)/python benchmarks/control_step.py
	$(BIN)/python benchmarks/sim_step.py
	$(BIN)/python benchmarks/users_direct.py
	$(BIN)/python benchmarks/study_variants.py
	$(BIN)/lfdassist bench

# Maintainers: regenerate the files shipped in src/ and docs/ (nothing else writes there).
skills: $(STAMP)
	$(BIN)/lfdassist skills build --shipped

images: $(STAMP)
	$(BIN)/lfdassist render scene --out docs/images/scene.png
	$(BIN)/lfdassist render trial --out docs/images/trial.gif
	$(BIN)/lfdassist skills plot --out docs/images/skills.png

examples: $(STAMP)
	$(BIN)/python -m lfdassist.examples._build

# Every result figure in README.md and docs/*.md, generated from the recorded runs under
# docs/data/ (docs/data/README.md: the records and the commands that write them), and the
# images drawn from a record (docs/images/time_budget.png, from the study's record).
# `make docs-check` (and tests/test_docs_generated.py) writes nothing and names each stale part.
DOCS_GENERATED := README.md $(wildcard docs/*.md)
DOCS := $(BIN)/python -m lfdassist.study._docs docs/data/study $(DOCS_GENERATED) \
	--data docs/data --images docs/images

docs: $(STAMP)
	$(DOCS)

docs-check: $(STAMP)
	$(DOCS) --check

# The records themselves: each target re-runs the commands the docs show and writes its
# records under docs/data/ (outputs under work/record/, ignored); then `make docs`.
RECORD := work/record

record-study: $(STUDY_STAMP)
	$(BIN)/lfdassist study --out $(RECORD)/study --overwrite
	cp $(RECORD)/study/study.json $(RECORD)/study/summary.csv $(RECORD)/study/stats.json docs/data/study/

record-evaluation: $(STAMP)
	$(BIN)/python -m lfdassist._records time docs/data/evaluation/time-sets.json \
		"build the default labelled sets" \
		$(BIN)/lfdassist evaluate sets --out $(RECORD)/default-sets --overwrite
	$(BIN)/python -m lfdassist._records sets $(RECORD)/default-sets docs/data/evaluation/sets.json
	$(BIN)/python -m lfdassist._records time docs/data/evaluation/time-run.json \
		"score dmp, hindsight and distance on the default sets" \
		$(BIN)/lfdassist evaluate run --set $(RECORD)/default-sets --predictor dmp \
		--predictor hindsight --predictor distance --out $(RECORD)/default-report
	$(BIN)/python -m lfdassist._records evaluation $(RECORD)/default-report/evaluation.json \
		docs/data/evaluation/default.json

record-bench: $(STAMP)
	taskset -c 0 $(BIN)/python benchmarks/lasa_reproduction.py \
		--record docs/data/benchmarks/lasa_reproduction.json
	taskset -c 0 $(BIN)/python benchmarks/generalisation.py \
		--record docs/data/benchmarks/generalisation.json
	taskset -c 0 $(BIN)/python benchmarks/control_step.py --runs 3 \
		--record docs/data/benchmarks/control-step.json

# Where assistance pays off: H1/H2 over planning and switch time, acceptance and skill (docs/study.md).
sensitivity: $(STAMP)
	$(BIN)/lfdassist sweep benchmarks/sensitivity.yaml --out sensitivity-results --resume

clean:
	rm -rf $(VENV) build dist src/*.egg-info .pytest_cache .mypy_cache .ruff_cache
