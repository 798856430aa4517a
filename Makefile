# Fresh machine: `make run` (sets up .venv, runs the default job), then `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup run test bench lint format clean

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

test: setup
	$(BIN)/python -m pytest -q

bench: setup
	$(BIN)/python -m vasctk.bench

lint: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: setup
	$(BIN)/ruff format .
	$(BIN)/ruff check --fix .

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
