# Quick start: `make demo` and `make test` work on a fresh machine with only Python.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test bench fuzz clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[test,docs]"
	touch $(STAMP)

demo: $(STAMP)
	$(PY) examples/spine_cylinder_plate.py
	$(PY) examples/law_plots.py
	$(PY) examples/planar_examples.py
	$(PY) examples/fig10_cylinder_plate.py
	$(PY) examples/fig11_bezier.py
	$(PY) examples/fig12_two_cylinders.py
	$(PY) examples/bracket.py
	$(PY) examples/corners.py
	$(PY) examples/arcs.py

test: $(STAMP)
	$(PY) -m pytest -q

bench: $(STAMP)
	$(PY) benchmarks/spine.py
	$(PY) benchmarks/planar.py
	$(PY) benchmarks/vs_occt.py
	$(PY) benchmarks/stages.py
	$(PY) benchmarks/scaling.py
	$(PY) benchmarks/memory.py
	$(PY) benchmarks/everyday.py

FUZZ_CASES ?= 2000
fuzz: $(STAMP)
	$(PY) benchmarks/fuzz.py -n $(FUZZ_CASES)

clean:
	rm -rf out .pytest_cache
