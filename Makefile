# The two quick-start commands of the README: `make demo` and `make test`.
# Each creates the virtual environment .venv if needed and installs porescale with every plugin
# package under plugins/ (editable), so both work on a fresh machine from a clean clone.
VENV ?= .venv
PY := $(VENV)/bin/python
PLUGIN_DIRS := $(patsubst %/pyproject.toml,%,$(wildcard plugins/*/pyproject.toml))

.PHONY: demo test install bench

$(VENV)/.installed: pyproject.toml $(wildcard plugins/*/pyproject.toml)
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[test]" $(foreach p,$(PLUGIN_DIRS),-e $(p))
	touch $@

install: $(VENV)/.installed

demo: $(VENV)/.installed
	$(VENV)/bin/porescale run configs/demo/rotating_disk.yaml --overwrite

test: $(VENV)/.installed
	$(PY) -m pytest -q tests $(foreach p,$(PLUGIN_DIRS),$(p)/tests)

bench: $(VENV)/.installed
	$(PY) benchmarks/bench_neighbours.py
