# Set-up and jobs for a fresh machine. Everything the project needs is installed from here.
PYTHON ?= python3
PIP := $(PYTHON) -m pip
REPORT_DIR ?= report

.PHONY: install install-all run test urdf-models

install:
	$(PIP) install -q -e .

install-all:
	$(PIP) install -q -e ".[all]"

# The main job on the embedded reference machine.
run: install
	bs-pin crosscheck
	bs-pin modes --stroke 0.75 --support fixed-fixed
	bs-pin modes --stroke 0.75 --support fixed-floating

test: install-all
	$(PYTHON) -m pytest -q

# Regenerate the committed URDF files of models/urdf/ (a test fails when they drift).
urdf-models: install
	$(PYTHON) scripts/generate_urdf_models.py
