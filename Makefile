# Two commands do all the set-up on a fresh machine:
#   make demo   - install into .venv and run the demo on the embedded default scenario
#   make test   - install into .venv with the dev extras and run every test
PYTHON ?= python3
VENV   ?= .venv
PIP    := $(VENV)/bin/python -m pip
# torch is pinned for CI to the CPU build this project trains on (tools/constraints-ci.txt).
CONSTRAINTS := tools/constraints-ci.txt

.PHONY: demo test install install-dev clean

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)

$(VENV)/.installed: $(VENV)/bin/python pyproject.toml
	$(PIP) install -q -c $(CONSTRAINTS) -e .
	touch $@

$(VENV)/.installed-dev: $(VENV)/bin/python pyproject.toml
	$(PIP) install -q -c $(CONSTRAINTS) -e '.[dev,live,train]'
	touch $@ $(VENV)/.installed

install: $(VENV)/.installed
install-dev: $(VENV)/.installed-dev

demo: $(VENV)/.installed
	$(VENV)/bin/aim-mav demo

test: $(VENV)/.installed-dev
	$(VENV)/bin/python -m pytest

clean:
	rm -rf $(VENV) build *.egg-info
