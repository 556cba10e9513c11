# Two set-up commands: `make demo` (install, then run the main job on bundled data) and `make test`.
PYTHON ?= python3.11
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
export MUJOCO_GL ?= egl

.PHONY: demo test lint install clean

install: $(STAMP)

# constraints.txt holds the exact versions this release is tested with (see its header).
$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[dev,kuka,ray]'
	touch $(STAMP)

# The main job on bundled data: a synthetic opening-bottle demonstration, learned by Chain-of-Modality
# with the built-in reasoner, compiled, executed on the simulated ALOHA, scored, reported; then the
# force events of a real Myo armband recording.
demo: $(STAMP)
	$(BIN)/com synth open_bottle demo-out --seed 0 --tracks simulated
	$(BIN)/com inspect demo-out/open_bottle-0000 --plot demo-out/timeline.png
	$(BIN)/com run demo-out/open_bottle-0000 --out demo-out/run
	$(BIN)/com score demo-out/run/plan.json demo-out/open_bottle-0000/plan.json
	$(BIN)/com report demo-out/run -o demo-out/report.html
	$(BIN)/com force tests/data/myo-emg/10000-1/7.txt --kind emg --rate 200 --channels 8 \
		--plot demo-out/force-myo-fist.png

test: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m pytest

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks

clean:
	rm -rf $(VENV) demo-out .pytest_cache .ruff_cache
