# The two quick-start commands of the README: `make demo` and `make test`.
# Each creates the virtual environment .venv if needed and installs porescale with every plugin
# package under plugins/ (editable), so both work on a fresh machine from a clean clone.
VENV ?= .venv
PY := $(VENV)/bin/python
PLUGIN_DIRS := $(patsubst %/pyproject.toml,%,$(wildcard plugins/*/pyproject.toml))

.PHONY: demo test install bench wheel

# `.[test]` pulls porescale[compare] (Dask, for compare/validate) and what tests/test_wheel.py needs
$(VENV)/.installed: pyproject.toml setup.py $(wildcard plugins/*/pyproject.toml)
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[test]" $(foreach p,$(PLUGIN_DIRS),-e $(p))
	touch $@

install: $(VENV)/.installed

demo: $(VENV)/.installed
	$(VENV)/bin/porescale run configs/demo/drainage.yaml --overwrite --threads 1
	$(PY) -m porescale.analysis.throat_occupancy out/demo/drainage --json out/demo/drainage/throats.json
	$(PY) -m porescale.analysis.drainage_report out/demo/drainage out/demo/drainage/report
	$(PY) -m porescale.analysis.phase_snapshots out/demo/drainage/run.h5 out/demo/drainage/demo_drainage.png --count 4 --curves --throats

test: $(VENV)/.installed
	$(PY) -m pytest -q tests $(foreach p,$(PLUGIN_DIRS),$(p)/tests)

bench: $(VENV)/.installed
	$(PY) benchmarks/bench_neighbours.py

# the wheel of porescale in dist/ (with the example configs inside): `pip install dist/porescale-*.whl`
wheel: $(VENV)/.installed
	rm -rf build dist/porescale-*.whl
	$(PY) -m pip wheel -q --no-deps --no-build-isolation -w dist .
	rm -rf build
