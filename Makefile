# The two commands of the README: `make study` (the main job) and `make test`.
# Each creates a local virtual environment in .venv and installs what it needs.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: study check test lint bench clean skills images examples docs docs-check sensitivity \
	record-study record-evaluation record-bench record-study-variants record-study-tables record-logs record-users record-sim

# Each stage says what it does and how long it took (seconds since the epoch: POSIX sh).
# The study installs the core dependencies and the `study` extra only ($(STUDY_STAMP));
# `make test` and the maintainers' targets install the `dev` extra, everything ($(STAMP)).
STUDY_STAMP := $(VENV)/.installed-study

$(BIN)/python:
	@echo "== creating the environment in $(VENV)"; t=$$(date +%s); \
	$(PYTHON) -m venv $(VENV) && $(BIN)/python -m pip install --upgrade pip && \
	echo "   done ($$(( $$(date +%s) - t )) s)"

$(STUDY_STAMP): pyproject.toml | $(BIN)/python
	@echo "== installing lfdassist with the study's dependencies: pip install -e '.[study]' (about a minute; pip says nothing while it unpacks)"; \
	t=$$(date +%s); $(BIN)/python -m pip install --progress-bar on -e '.[study]' && \
	echo "   done ($$(( $$(date +%s) - t )) s)"
	@touch $(STUDY_STAMP)

$(STAMP): pyproject.toml | $(BIN)/python
	@echo "== installing lfdassist with every extra and the tools: pip install -e '.[dev]' (a few minutes; pip says nothing while it unpacks)"; \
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

# docs/study.md's figures of other studies than the default: the DMP method's forms, the
# literal settings, the clear layout, the earlier populations, seed 1 (each a study under
# work/record/variants/, its study.json, summary.csv and stats.json kept under
# docs/data/study-variants/NAME/, and the page's tables made from those; about 10 min on
# two cores), and the outputs' size per --logs (record-logs).
VARIANTS := $(RECORD)/variants
VARIANT := $(BIN)/lfdassist study --overwrite --logs none
DMP_ONLY := $(VARIANT) --methods dmp
KEPT := docs/data/study-variants
STUDIES := $(BIN)/python -m lfdassist.study._study_records studies

record-study-variants: $(STUDY_STAMP)
	$(DMP_ONLY) --param dmp.motion=rollout --out $(VARIANTS)/rollout
	$(DMP_ONLY) --param dmp.blend_axes=active --out $(VARIANTS)/active
	$(DMP_ONLY) --param dmp.blend_axes=all --out $(VARIANTS)/all
	$(DMP_ONLY) --param dmp.lookahead=0.05 --out $(VARIANTS)/lookahead-0.05
	$(DMP_ONLY) --param dmp.lookahead=0.2 --out $(VARIANTS)/lookahead-0.2
	$(DMP_ONLY) --param dmp.restart_on_pause=false --out $(VARIANTS)/no-restart
	$(DMP_ONLY) --param dmp.preset=paper --out $(VARIANTS)/paper
	$(VARIANT) --param dmp.preset=paper --param dmp.predictor=cosine --param dmp.evidence=step \
		--param hindsight.targets=pose --out $(VARIANTS)/literal
	$(VARIANT) --layout clear --out $(VARIANTS)/clear
	$(VARIANT) --population demo-like,direct,axis --out $(VARIANTS)/populations
	$(VARIANT) --seed 1 --out $(VARIANTS)/seed-1
	for v in rollout active all lookahead-0.05 lookahead-0.2 no-restart paper literal clear \
		populations seed-1; do mkdir -p $(KEPT)/$$v && \
		cp $(VARIANTS)/$$v/study.json $(VARIANTS)/$$v/summary.csv $(VARIANTS)/$$v/stats.json \
		$(KEPT)/$$v/ || exit 1; done
	$(MAKE) record-study-tables

# The tables of those studies, from what docs/data/study-variants/ keeps of them (seconds).
record-study-tables: $(STUDY_STAMP)
	$(STUDIES) $(KEPT)/dmp-forms.json \
		"the DMP method's forms: 6 people users x 5 trials, kinematic, seed 0" "DMP form" \
		--column "time (s)" "{dmp:time}" --column success "{dmp:success_rate} %" \
		--column "restarts (in switches)" "{dmp:restarts} ({dmp:restarts_switch})" \
		--column away "{dmp:away_share:1} %" --column "path (m)" "{dmp:path_length_m}" \
		--column accuracy "{dmp:accuracy} %" --column "mode switches" "{dmp:mode_switches}" \
		--row "default (pursuit, hybrid blend)" docs/data/study people \
		--row "the paper's open-loop motion (\`motion=rollout\`)" $(KEPT)/rollout people \
		--row "blend of the active mode only (\`blend_axes=active\`)" $(KEPT)/active people \
		--row "the paper's 6-D blend (\`blend_axes=all\`)" $(KEPT)/all people \
		--row "pursuit look-ahead 0.05 of the skill (\`lookahead=0.05\`)" \
			$(KEPT)/lookahead-0.05 people \
		--row "pursuit look-ahead 0.2 (\`lookahead=0.2\`)" $(KEPT)/lookahead-0.2 people \
		--row "no restart after pauses (\`restart_on_pause=false\`)" $(KEPT)/no-restart people \
		--row "Algorithm 1's assistance (\`preset=paper\`)" $(KEPT)/paper people
	$(STUDIES) $(KEPT)/settings.json \
		"mean time per trial (failed trials at 180 s) and success per setting and population" \
		setting --column population "{population}" \
		--column DMP-based "{dmp:time} s, {dmp:success}" \
		--column hindsight "{hindsight:time} s, {hindsight:success}" \
		--column direct "{direct:time} s, {direct:success}" \
		--row default docs/data/study people \
		--row "DMP: Algorithm 1's assistance (\`dmp.preset=paper\`)" $(KEPT)/paper people \
		--row "literal: \`dmp.preset=paper\`, the cosine (\`dmp.predictor=cosine\`, \`dmp.evidence=step\`), hindsight's pose targets (\`hindsight.targets=pose\`)" \
			$(KEPT)/literal people \
		--row "the cup off the carry path (\`--layout clear\`)" $(KEPT)/clear people \
		--row "default (\`--population demo-like\`)" $(KEPT)/populations demo-like \
		--row default $(KEPT)/populations direct \
		--row default $(KEPT)/populations axis

# The default study's outputs per --logs (docs/study.md, "Outputs"): du -sb of each folder.
record-logs: $(STUDY_STAMP)
	$(BIN)/lfdassist study --overwrite --logs full --out $(VARIANTS)/logs-full
	$(BIN)/lfdassist study --overwrite --logs compact --out $(VARIANTS)/logs-compact
	$(BIN)/lfdassist study --overwrite --logs none --out $(VARIANTS)/logs-none
	$(BIN)/python -m lfdassist._records sizes docs/data/study-variants/logs.json \
		"outputs of the default study per --logs, bytes of the files in the folder and in its logs/" \
		--row full $(VARIANTS)/logs-full --row compact $(VARIANTS)/logs-compact \
		--row none $(VARIANTS)/logs-none

# docs/users.md's tables: the people population's fit at seeds 0-2 (about a minute) and
# every population under direct control (the Python loop: 2-5 min on one core).
record-users: $(STAMP)
	$(BIN)/python -m lfdassist.study._study_records calibration docs/data/users/calibration.json
	taskset -c 0 $(BIN)/python benchmarks/users_direct.py --record docs/data/users/direct.json

# docs/sim.md's table: the model's accuracy, the step times, the scripted trials (a minute).
record-sim: $(STAMP)
	taskset -c 0 $(BIN)/python benchmarks/sim_step.py --record docs/data/sim/measured.json

# Where assistance pays off: H1/H2 over planning and switch time, acceptance and skill (docs/study.md).
sensitivity: $(STUDY_STAMP)
	$(BIN)/lfdassist sweep benchmarks/sensitivity.yaml --out sensitivity-results --resume

clean:
	rm -rf $(VENV) build dist src/*.egg-info .pytest_cache .mypy_cache .ruff_cache
