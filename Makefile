# Set-up and jobs for a fresh machine. Everything the project needs is installed from here.
# Everything goes into a virtual environment of the project's own (.venv), so a fresh machine
# gets exactly what these files install and nothing installed by hand leaks in.
SYSTEM_PYTHON ?= python3
VENV ?= .venv
PYTHON := $(VENV)/bin/python
PIP := $(PYTHON) -m pip
BS_PIN := $(VENV)/bin/bs-pin
REPORT_DIR ?= report

# Debian packages: headless Chromium for the viewer tests, BLAS/LAPACK runtime for OpenSeesPy.
DEBIAN_PACKAGES := chromium chromium-driver libblas3 liblapack3

.PHONY: install install-all system-deps venv run test test-fast test-portability urdf-models bench mutation

$(PYTHON):
	$(SYSTEM_PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip

venv: $(PYTHON)

install: $(PYTHON)
	$(PIP) install -q -e .

install-all: system-deps $(PYTHON)
	$(PIP) install -q -e ".[all]"

system-deps:
	@missing=""; for p in $(DEBIAN_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing >/dev/null; \
	fi

# The main job on the embedded reference machine: every study, the findings, the cross-check.
# (OpenSeesPy, for the FE validation in the report, needs the Debian BLAS/LAPACK runtime.)
run: system-deps $(PYTHON)
	$(PIP) install -q -e ".[fe]"
	$(BS_PIN) report --out $(REPORT_DIR)
	@echo "the report is $(REPORT_DIR)/index.html"

# The whole suite, in parallel over the machine's cores (pytest-xdist); every test has the
# time limit of pyproject.toml, so a hang fails naming the test.
test: install-all
	$(PYTHON) -m pytest -q -n auto --dist loadgroup

# The edit loop: every test not marked slow (each of those needs more than a few seconds).
test-fast: install-all
	$(PYTHON) -m pytest -q -n auto --dist loadgroup -m "not slow"

# The suite under other CPUs' kernels (docs/testing.md): numpy's OpenBLAS picks its kernels by
# CPU, OPENBLAS_CORETYPE forces another CPU's (SkylakeX only where this CPU has AVX-512), and
# NPY_DISABLE_CPU_FEATURES lowers numpy's own SIMD dispatch to the X86_V2 baseline. Not in CI:
# it takes the suite's time once per lane. Ends with one line per lane, and fails if any failed.
PORTABILITY_CORES ?= Haswell Sandybridge Prescott $(if $(shell grep -qw avx512f /proc/cpuinfo 2>/dev/null && echo y),SkylakeX)
test-portability: install-all
	@status=0; summary=""; \
	for lane in default $(PORTABILITY_CORES) numpy-x86-v2; do \
	  case $$lane in \
	    default) set -- env;; \
	    numpy-x86-v2) set -- env "NPY_DISABLE_CPU_FEATURES=X86_V3 X86_V4";; \
	    *) set -- env OPENBLAS_CORETYPE=$$lane;; \
	  esac; \
	  echo "== $$lane"; \
	  "$$@" $(PYTHON) -m pytest -q -n auto --dist loadgroup -p no:cacheprovider > .portability-$$lane.log 2>&1 || status=1; \
	  summary="$$summary$$lane: $$(tail -n 1 .portability-$$lane.log)\n"; \
	  tail -n 1 .portability-$$lane.log; \
	done; \
	printf "portability (logs in .portability-*.log):\n$$summary"; exit $$status

# Regenerate the committed URDF files of models/urdf/ (a test fails when they drift).
urdf-models: install
	$(PYTHON) scripts/generate_urdf_models.py

# Side-by-side timings of the naive, fast and bare-LAPACK paths (see docs/performance.md).
bench: install
	$(PYTHON) scripts/bench_sweep.py

# Mutation testing of the physics and studies modules (slow, not in CI; docs/testing.md).
# MUTATION_CHILDREN: parallel mutants (the machine has 2 cores, shared); MUTATION_TIMEOUT [s]
# bounds the whole run (mutmut resumes where it stopped: run it again to go on); MUTANTS: a
# pattern of mutant names, e.g. MUTANTS='bs_pin.model.layout*'. BS_PIN_DERANDOMIZE=1 fixes the
# hypothesis examples; the mutated copy comes first through pytest's pythonpath (pyproject).
MUTATION_CHILDREN ?= 1
MUTATION_TIMEOUT ?= 7200
mutation: install
	$(PIP) install -q -e ".[mutation]"
	BS_PIN_DERANDOMIZE=1 timeout $(MUTATION_TIMEOUT) \
	  $(VENV)/bin/mutmut run --max-children $(MUTATION_CHILDREN) $(MUTANTS); \
	  status=$$?; [ $$status -eq 0 ] || [ $$status -eq 124 ] || exit $$status
	$(VENV)/bin/mutmut results
