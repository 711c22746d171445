# Set-up and jobs for a fresh machine. Everything the project needs is installed from here.
PYTHON ?= python3
PIP := $(PYTHON) -m pip
REPORT_DIR ?= report

# Debian packages: headless Chromium for the viewer tests, BLAS/LAPACK runtime for OpenSeesPy.
DEBIAN_PACKAGES := chromium chromium-driver libblas3 liblapack3

.PHONY: install install-all system-deps run test urdf-models

install:
	$(PIP) install -q -e .

install-all: system-deps
	$(PIP) install -q -e ".[all]"

system-deps:
	@missing=""; for p in $(DEBIAN_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing >/dev/null; \
	fi

# The main job on the embedded reference machine: every study, the findings, the cross-check.
run: install
	bs-pin report --out $(REPORT_DIR)
	@echo "open $(REPORT_DIR)/index.html"

test: install-all
	$(PYTHON) -m pytest -q

# Regenerate the committed URDF files of models/urdf/ (a test fails when they drift).
urdf-models: install
	$(PYTHON) scripts/generate_urdf_models.py
