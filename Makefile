# Two entry points, both create .venv on first use (only Python 3.11+ needed).
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: render test clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test]'
	touch $(STAMP)

render: $(STAMP)  ## render the built-in default scene to fovray.png
	$(BIN)/fovray render --out fovray.png

test: $(STAMP)  ## run the CPU test suite, one worker per core of two (docs/tests.md)
	$(BIN)/python -m pytest -q -n 2

clean:
	rm -rf $(VENV) fovray.png fovray.json
