# The README's two commands: `make demo` (main job) and `make test` (test suite).
# Both create .venv/ if needed (installing python3-venv with apt-get as root on Debian when the
# system Python lacks it), install sunsim into it (editable, with test extras), make sure a usable
# libLLVM is present (installing libllvm19 with apt-get as root on Debian), and run.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.sunsim-installed
OUT    := out

.PHONY: demo test setup clean

setup: $(STAMP)
	@./tools/ensure-llvm.sh $(PY)

$(STAMP): pyproject.toml
	@./tools/ensure-python.sh $(PYTHON)
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -e ".[test]"
	@touch $(STAMP)

# The demo: Sun-E scene 1's ground truth, a full-resolution irradiance frame of scene 4 (sun
# image, ghosts), 1 s of scene 1 simulated around the Sun's centre crossing (a 320x180 binned
# preview, ~1 min on 2 cores), its event frame, both sun-sensing benchmarks and a statistics
# report (HTML) — everything in out/.
DEMO := $(OUT)/sun-e-01
demo: setup
	$(VENV)/bin/sunsim check scenes/sun-e-01.toml
	$(VENV)/bin/sunsim telemetry scenes/sun-e-01.toml -o $(DEMO)/telemetry.csv --plot $(DEMO)/sun-path.png
	$(VENV)/bin/sunsim render scenes/sun-e-04.toml --time 30.5 -o $(OUT)/sun-e-04/frame-30.5s.npz --png
	$(VENV)/bin/sunsim simulate scenes/sun-e-01.toml -o $(DEMO)/scene01-29s-preview.h5 --start 29 --duration 1 --scale 0.25 --force
	$(VENV)/bin/sunsim show $(DEMO)/scene01-29s-preview.h5 --t0 29.5 --window 10ms -o $(DEMO)/event-frame-29.5s.png
	$(VENV)/bin/sunsim benchmark $(DEMO)/scene01-29s-preview.h5 --json $(DEMO)/benchmark.json --figure $(DEMO)/benchmark-track.png
	$(VENV)/bin/sunsim validate $(DEMO)/scene01-29s-preview.h5 --report $(DEMO)/report
	@echo "demo outputs in $(OUT)/: open $(DEMO)/report/report.html"

test: setup
	$(PY) -m pytest -q

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache
