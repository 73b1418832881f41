# Every target that CI or the README names is defined here; CI runs `make lint test`.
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
# Unattended runs: explorers draw their default instead of starting widgets (see gh.explore).
BATCH := GLIDER_BATCH=1

.PHONY: help setup test test-unit test-notebooks notebooks lab lint report run sweep bench clean

help: ## List the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | sed -E 's/:.*## /\t/' | expand -t 18

$(STAMP): environment.txt
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -r environment.txt
	$(BIN)/python -m ipykernel install --sys-prefix --name $(KERNEL) --display-name "Python (glider)"
	@# Put the project folder on the venv's path, so notebooks (run in notebooks/) import the helper.
	$(BIN)/python -c 'import site, sys; open(site.getsitepackages()[0] + "/glider_project.pth", "w").write(sys.argv[1] + "\n")' "$(CURDIR)"
	touch $@

setup: $(STAMP) ## Create .venv from environment.txt and install the "glider" Jupyter kernel

test: test-unit test-notebooks ## Unit tests, then nbval over the stored notebook outputs

test-unit: $(STAMP) ## pytest over tests/
	$(BIN)/python -m pytest

test-notebooks: $(STAMP) ## pytest --nbval over notebooks/ (every cell's output compared)
ifeq ($(NOTEBOOKS),)
	@echo "test-notebooks: notebooks/ holds no notebook yet; nothing to compare"
else
	$(BATCH) $(BIN)/python -m pytest --nbval --nbval-current-env -p no:cacheprovider \
	  --nbval-sanitize-with tests/nbval_sanitize.cfg $(NOTEBOOKS)
endif

notebooks: $(STAMP) ## Re-execute every notebook in place from a clean kernel (stored outputs)
	@for nb in $(NOTEBOOKS); do \
	  echo "== $$nb"; \
	  $(BATCH) $(BIN)/papermill "$$nb" "$$nb" --cwd notebooks -k $(KERNEL) --execution-timeout 900 --progress-bar || exit 1; \
	  $(BIN)/python tests/notebook_tools.py normalize "$$nb" || exit 1; \
	done

lab: $(STAMP) ## Start JupyterLab on notebooks/
	$(BIN)/jupyter lab --notebook-dir=notebooks $(if $(filter 0,$(shell id -u)),--allow-root)

lint: $(STAMP) ## ruff over the helper, the tests and the notebooks
	$(BIN)/ruff check glider_helpers.py tests $(NOTEBOOKS)

report: $(STAMP) ## Execute every notebook into build/notebooks/, render build/report/index.html
	rm -rf build/notebooks build/report build/ledger build/figures
	mkdir -p build/notebooks
	@for nb in $(NOTEBOOKS); do \
	  name=$$(basename "$$nb" .ipynb); echo "== $$name"; \
	  $(BATCH) $(BIN)/papermill "$$nb" "build/notebooks/$$name.ipynb" --cwd notebooks -k $(KERNEL) \
	    --execution-timeout 900 --progress-bar \
	    || { echo "make report: notebook $$name failed, in the cell shown above" >&2; exit 1; }; \
	done
	@# Offline reading: plain-text (unicode) maths before LaTeX, which needs MathJax from the web.
	$(BIN)/jupyter nbconvert --to html --no-input --log-level WARN \
	  --TagRemovePreprocessor.enabled=True --TagRemovePreprocessor.remove_cell_tags=explore \
	  $(foreach mime,text/html text/markdown image/png text/plain text/latex,--NbConvertBase.display_data_priority=$(mime)) \
	  --output-dir build/report build/notebooks/*.ipynb
	$(BIN)/python tests/notebook_tools.py index
	@echo "open build/report/index.html"

run: $(STAMP) ## One notebook with parameters: make run NB=03_simulation P="-p CD 0.155 -p CL 5.746"
	@test -n "$(NB)" || { echo 'usage: make run NB=03_simulation P="-p CD 0.155 -p CL 5.746"' >&2; exit 2; }
	$(BIN)/python tests/notebook_tools.py run $(NB) $(P)

sweep: $(STAMP) ## Table 4.1's cases and a grid of starts; writes build/sweep/summary.csv
	$(BIN)/python tests/notebook_tools.py sweep

bench: $(STAMP) ## Accuracy per cost against the report's own loop; writes build/bench.json
	$(BIN)/python tests/benchmark.py

clean: ## Remove build/ and caches (keeps .venv)
	rm -rf build .pytest_cache .ruff_cache
	find . -name __pycache__ -type d -prune -not -path './$(VENV)/*' -exec rm -rf {} +
