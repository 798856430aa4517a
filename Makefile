# Fresh machine: `make run` (sets up .venv, runs the default job), then `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup run test results bench lint format docs gallery anatomy-sets clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	# torch first and pinned: a loose requirement pulls a CUDA build of several GB
	$(BIN)/pip install -q torch==2.13.0
	$(BIN)/pip install -q -e ".[dev]"
	touch $(STAMP)

setup: $(STAMP)

# the default job: DSAC-AE learns the one-fork phantom from images, then its best checkpoint
# is evaluated on 20 episodes it was not selected on (seeds 20000+)
run: setup
	$(BIN)/vasctk phantom show phantom=fork out=outputs/phantom_fork.png
	run=outputs/quickstart/$$(date +%Y-%m-%d_%H-%M-%S); \
	$(BIN)/vasctk train experiment=quickstart hydra.run.dir=$$run && \
	$(BIN)/vasctk eval run=$$run eval.seed=20000 eval.episodes=20

# two workers, one thread each (tests/conftest.py), each file's tests on one worker in their
# order (their shared fixtures are built once per file); TEST_JOBS=0 runs it in one process
TEST_JOBS ?= 2
test: setup
	$(BIN)/python -m pytest -q -n $(TEST_JOBS) --dist loadfile

# the README's results table and docs/results/index.md, from the archived studies that
# docs/results/current.yaml names, and its speed table from the newest docs/benchmarks/
# file (a test fails when the committed ones differ)
results: setup
	$(BIN)/vasctk report docs/results summary=true
	$(BIN)/python -m vasctk.bench table

# outputs/bench.json with the machine and commit; `python -m vasctk.bench publish` then
# copies it under docs/benchmarks/ and rebuilds the speed tables
bench: setup
	$(BIN)/python -m vasctk.bench

# the documentation site (MkDocs, API pages from the docstrings) into outputs/site;
# warnings are errors (mkdocs.yml: strict), as in tests/test_docs.py
docs: setup
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build

# which targets of the mixed anatomy sets the expert reaches (vasctk/phantoms/anatomy_sets.json);
# rerun after changing the generator, the wire or the expert
anatomy-sets: setup
	$(BIN)/python -m vasctk.evaluation.reachability

# redraw docs/gallery/: every built-in phantom, a sample of the generated anatomies, the mixed sets
gallery: setup
	for p in fig1 fig8 fork straight side_branch arch; do \
	  $(BIN)/vasctk phantom show phantom=$$p out=docs/gallery/phantom_$$p.png || exit 1; done
	for s in 0 1 100 200; do \
	  $(BIN)/vasctk phantom show phantom=procedural phantom.name=proc$$s \
	    out=docs/gallery/phantom_proc$$s.png || exit 1; done
	$(BIN)/python -m vasctk.phantoms.gallery docs/gallery

# ruff, then mypy over vasctk/ (pyproject.toml's tool.mypy); CI runs it before the tests
lint: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

format: setup
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
