# Every target that CI or the README names is defined here; CI (.ci/run) runs `make lint test exercises stranger report cases pdf`.
SHELL := /bin/bash
.DEFAULT_GOAL := help
.DELETE_ON_ERROR:

PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
KERNEL := glider
NOTEBOOKS := $(sort $(wildcard notebooks/*.ipynb))
# An inherited backend (e.g. MPLBACKEND=Agg) must not decide how notebooks draw.
unexport MPLBACKEND
# Caches and runtime files live in build/, so a read-only or unusual HOME changes nothing
# (matplotlib would warn on stderr, which nbval counts as an output).
CACHE := $(CURDIR)/build/.cache
export MPLCONFIGDIR := $(CACHE)/matplotlib
export IPYTHONDIR := $(CACHE)/ipython
export JUPYTER_RUNTIME_DIR := $(CACHE)/jupyter-runtime
export XDG_CACHE_HOME := $(CACHE)
$(shell mkdir -p $(MPLCONFIGDIR) $(IPYTHONDIR) $(JUPYTER_RUNTIME_DIR))
# This project's own helper and modules first (the venv's .pth names the checkout it was made
# in; a copy of the project, as make bench builds, must run its own code).
export PYTHONPATH := $(CURDIR):$(CURDIR)/notebooks$(if $(PYTHONPATH),:$(PYTHONPATH))
# make run hands these to Python through the environment; no shell ever re-reads them.
export NB P
# The book's pipeline (notebooks/book/): executing, caching, rendering, printing.
BOOK := $(BIN)/python -m book

.PHONY: help setup test test-unit test-notebooks test-probe notebooks lab lab-update lint report pdf run sweep cases ends exercises stranger bench clean

help: ## List the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed -E 's/:.*## /\t/' | expand -t 18

$(STAMP): environment.txt
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	@# The lock lists every package: --no-deps installs exactly it (see environment.txt).
	@echo "make setup: creating .venv from environment.txt, $$(grep -c '==' environment.txt) pinned packages (one to two minutes; pip names each as it installs it)"
	@# pip's warnings go to a file: on some machines pip's own configuration names index
	@# folders that are not there, and pip warns of each once per package (over a hundred
	@# lines that are not about the project). Any other warning, and every error, is shown.
	set -o pipefail; $(BIN)/python -m pip install --progress-bar off --disable-pip-version-check --no-deps -r environment.txt 2> $(VENV)/pip-warnings.log | grep --line-buffered -E '^(Collecting|Processing|Successfully installed)' | sed -u -E 's/^(Collecting|Processing) /  installing /' || { cat $(VENV)/pip-warnings.log >&2; exit 1; }
	@grep -v "is ignored: it is neither a file nor a directory" $(VENV)/pip-warnings.log >&2 || true
	@n=$$(grep -c "is ignored: it is neither a file nor a directory" $(VENV)/pip-warnings.log); [ "$$n" = 0 ] || echo "make setup: pip also printed $$n warnings about index folders that this machine's pip configuration names and that are not there (not about the project): $(VENV)/pip-warnings.log"
	@# JupyterLab on an offline machine: no news or update checks (make lab).
	mkdir -p $(VENV)/share/jupyter/lab/settings
	printf '%s\n' '{"@jupyterlab/apputils-extension:notification": {"fetchNews": "false", "checkForUpdates": false}}' > $(VENV)/share/jupyter/lab/settings/overrides.json
	$(BIN)/python -m ipykernel install --sys-prefix --name $(KERNEL) --display-name "Python (glider)"
	@# Put the project folder (the helper) and notebooks/ (the chapters' modules) on the venv's path.
	$(BIN)/python -c 'import site, sys; open(site.getsitepackages()[0] + "/glider_project.pth", "w").write(sys.argv[1] + "\n" + sys.argv[1] + "/notebooks\n")' "$(CURDIR)"
	touch $@

setup: $(STAMP) ## Create .venv from environment.txt and install the "glider" Jupyter kernel

test: $(STAMP) ## Unit tests and nbval over the stored outputs under the round-off probe, side by side
	@# The two share nothing, so they run at once, the unit tests in one process (workers
	@# would cost more CPU than they save while the probe keeps the other core busy); each
	@# one's output is printed whole when it finishes.
	$(MAKE) --no-print-directory -j2 --output-sync=target test-unit test-probe UNIT_WORKERS=0
	@echo "make test: passed -- the unit tests, and every stored notebook output again under the round-off probe"

UNIT_WORKERS ?= auto
test-unit: $(STAMP) ## pytest over tests/, one worker per core
	$(BIN)/python -m pytest -n $(UNIT_WORKERS)

test-notebooks: $(STAMP) ## pytest --nbval over notebooks/ (every cell's output compared)
	$(BIN)/python tests/nbcheck.py $(NOTEBOOKS)

test-probe: $(STAMP) ## nbval with the last bits of the arithmetic moved: every output as stored, no round-off printed
	$(BIN)/python tests/nbcheck.py --probe $(NOTEBOOKS)

notebooks: $(STAMP) ## Re-execute every notebook (or NB=...) from a clean kernel and store it (a failure stores none)
	$(BOOK) notebooks

LAB_COPIES := notebooks/my_copies
lab: $(STAMP) ## JupyterLab on your own copies of the chapters (notebooks/my_copies/, made on first use)
	@$(BOOK) lab-copies
	@$(BIN)/jupyter trust $(LAB_COPIES)/*.ipynb > /dev/null
	@# What the copies write goes to build/lab/, whatever GLIDER_BUILD says: never the report's.
	GLIDER_BUILD=$(CURDIR)/build/lab $(BIN)/jupyter lab --notebook-dir=$(LAB_COPIES) --KernelManager.transport=ipc $(if $(filter 0,$(shell id -u)),--allow-root)

lab-update: $(STAMP) ## Take newer chapters into your copies, keeping your answers (the your-answer cells)
	@$(BOOK) lab-update

lint: $(STAMP) ## ruff over the helper, the tests, the notebooks and the modules beside them
	$(BIN)/ruff check glider_helpers.py tests notebooks/*.py $(NOTEBOOKS)

report: $(STAMP) ## Execute what changed, then render the book: build/report/index.html (GLIDER_BUILD moves build/)
	@$(BOOK) report

pdf: $(STAMP) ## The report (brought up to date first) printed to build/glider-report.pdf by the system Chromium
	@$(BOOK) pdf

run: $(STAMP) ## One notebook with parameters: make run NB=03_simulation P="-p CD 0.155 -p CL 5.746"
	$(BOOK) run

sweep: $(STAMP) ## The cases, two off Table 4.1, explorers at their sliders' ends, 03 over a grid of starts: build/sweep/summary.csv
	$(BOOK) sweep

cases: $(STAMP) ## Every chapter that takes CD, CL at each of Table 4.1's four cases, side by side (CI runs it)
	$(BOOK) cases

ends: $(STAMP) ## Every chapter 01-05 (or NB=...) at both ends of the range its story holds for, and just beyond each (refused by name)
	$(BOOK) ends

exercises: $(STAMP) ## Every chapter (or NB=...) with answers=True: each check says right, and names a usual slip
	$(BIN)/python tests/exercises.py

stranger: $(STAMP) ## The stranger's probe of the input contract, every case (CI runs it; make test does not)
	$(BIN)/python tests/stranger.py

bench: $(STAMP) ## Accuracy per cost against the report's own loop; writes build/bench.json
	$(BIN)/python tests/benchmark.py

clean: ## Remove build/ and caches (keeps .venv)
	rm -rf build .pytest_cache .ruff_cache
	find . -name __pycache__ -type d -prune -not -path './$(VENV)/*' -exec rm -rf {} +
