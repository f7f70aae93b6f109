# Two commands do all the set-up on a fresh machine: `make run` and `make test`.
# Both bootstrap .venv from the pinned requirements.txt when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

# Fast DDS would otherwise send multicast discovery out of the machine's interface.
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export MPLBACKEND ?= Agg

.PHONY: run test bench venv clean

venv: $(STAMP)

# The editable installs get their bytecode compiled as pip and colcon compile an installed package's:
# where PYTHONDONTWRITEBYTECODE is set (this machine, CI), every start would compile them again.
$(STAMP): requirements.txt src/knee_wear_core/setup.py src/knee_sim_ros/setup.py
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r requirements.txt
	$(BIN)/python -m pip install --quiet --no-deps -e src/knee_wear_core -e src/knee_sim_ros
	$(BIN)/python -m compileall -q src bench
	touch $(STAMP)

# The main job on the shipped default: the DM fluoroscopy gait replayed through the node graph.
run: $(STAMP)
	$(BIN)/knee-sim run --out out

test: $(STAMP)
	$(BIN)/python -m pytest -q -rs --durations=25 tests

BENCHES := bench/closed_form.py bench/contact.py bench/wear.py bench/graph.py bench/replay.py bench/sweep.py bench/recorder.py

bench: $(STAMP)
	for b in $(BENCHES); do $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) build install log out
