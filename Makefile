# The two commands a user types on a fresh machine are `make demo` and `make test`.
# Each target creates .venv if it is missing and installs the project with the extras it needs.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
OUT    ?= out/demo
# Every install takes the versions of constraints.txt (a set that reproduces the README's figures).
PIP    := $(PY) -m pip install --quiet -c constraints.txt

.PHONY: demo test test-all lint docs bench clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

# One stamp per set of extras; a change to pyproject.toml or constraints.txt reinstalls.
$(VENV)/.installed-base: pyproject.toml constraints.txt | $(PY)
	$(PIP) -e .
	touch $@

# The tests cover the optional adapters too (Gymnasium, tables, gridded fields) and build the
# documentation: the suite installs their extras.
$(VENV)/.installed-dev: pyproject.toml constraints.txt | $(PY)
	$(PIP) -e '.[dev,gym,data,docs]'
	touch $@ $(VENV)/.installed-base

$(VENV)/.installed-all: pyproject.toml constraints.txt | $(PY)
	$(PIP) -e '.[dev,gym,data,docs,cluster]'
	touch $@ $(VENV)/.installed-dev $(VENV)/.installed-base

demo: $(VENV)/.installed-base
	MUJOCO_GL=$${MUJOCO_GL:-egl} $(PY) scripts/demo.py --out $(OUT)

# ruff (settings in pyproject.toml) before the tests: lint, and the formatting left as ruff writes it.
lint: $(VENV)/.installed-dev
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

test: lint
	MUJOCO_GL=$${MUJOCO_GL:-egl} $(PY) -m pytest
	$(MAKE) --no-print-directory docs

test-all: $(VENV)/.installed-all lint
	MUJOCO_GL=$${MUJOCO_GL:-egl} $(PY) -m pytest -m ''
	$(MAKE) --no-print-directory docs

# The documentation site (mkdocs.yml): the generated pages from their JSON, then a build in which
# any warning (a broken link, an unresolved reference, a bad docstring) fails.
docs: $(VENV)/.installed-dev
	$(PY) scripts/docs/pages.py
	NO_MKDOCS_2_WARNING=1 $(PY) -m mkdocs build --strict

bench: $(VENV)/.installed-base
	$(PY) scripts/benchmark.py

clean:
	rm -rf $(VENV) build dist out site .pytest_cache
