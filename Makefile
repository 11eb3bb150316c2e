# Two commands for a fresh machine: `make mission` and `make test`.
# Both bootstrap .venv with the exact versions of constraints.txt (the
# ranges are in pyproject.toml) and install the Debian packages they need
# (graphviz's dot, Mesa EGL for headless rendering, Xvfb and Mesa GLX for the
# `renderer: gl` camera) when those are missing.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
DEB_PACKAGES := graphviz libegl1 libegl-mesa0 libgl1-mesa-dri xvfb libglx-mesa0
OUT ?= out
# pytest-xdist workers for the test tiers (XDIST= runs in one process).
XDIST ?= -n 2
# The manual's notebooks: QUICK=1 short runs (the default), QUICK=0 in full.
QUICK ?= 1

.PHONY: mission test test-slow test-all lint docs pictures results bench deb venv clean

mission: venv
	$(VENV)/bin/drake-quad mission --out $(OUT)/mission

# The fast tier: everything but the tests marked slow.
test: venv lint
	MPLBACKEND=Agg $(PY) -m pytest -q -m "not slow" $(XDIST) --durations=10

# The slow tier: whole missions, campaigns, notebooks, reproduce, the
# install check.
test-slow: venv
	MPLBACKEND=Agg $(PY) -m pytest -q -m slow $(XDIST) --durations=10

# Every test.
test-all: venv lint
	MPLBACKEND=Agg $(PY) -m pytest -q $(XDIST) --durations=20

# The pinned linter (ruff, pyproject.toml [tool.ruff]).
lint: venv
	$(VENV)/bin/ruff check drake_quad tests docs

# The manual: warnings are errors; then no link of the built pages dangles.
docs: venv
	rm -rf docs/_build/html
	DRAKE_QUAD_QUICK=$(QUICK) $(PY) -m sphinx -W --keep-going -q -b html docs docs/_build/html
	$(PY) docs/check_links.py docs/_build/html

# The README's and the manual's pictures, from a real run of the short mission.
pictures: venv
	$(PY) docs/make_pictures.py --out docs/images

# The results pages of the manual, from the outputs of the campaigns, the
# bench and reproduce under $(OUT) (docs/results/index.md names the commands).
results: venv
	$(PY) docs/make_results.py --outputs $(OUT) --pages docs/results

bench: venv
	$(VENV)/bin/drake-quad bench --out $(OUT)/bench

venv: deb $(STAMP)

$(STAMP): pyproject.toml constraints.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -c constraints.txt -e '.[test,docs]'
	touch $(STAMP)

# Installs the Debian packages only when one of them is missing.
deb:
	@missing=""; for p in $(DEB_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  SUDO=""; [ "$$(id -u)" = 0 ] || SUDO=sudo; \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing; \
	fi

clean:
	rm -rf $(OUT) $(VENV) docs/_build docs/_generated
