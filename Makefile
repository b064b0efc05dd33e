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

# Two processes (pytest-xdist), a file each at a time: module fixtures are built once. Warp's
# kernel cache takes concurrent compiles (each builds in its own folder, then renames it in).
test: $(STAMP)  ## run the CPU test suite
	$(BIN)/python -m pytest -q -n 2 --dist loadfile

clean:
	rm -rf $(VENV) fovray.png fovray.json
