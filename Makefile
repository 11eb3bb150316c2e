# Two commands for a fresh machine: `make mission` and `make test`.
# Both bootstrap .venv with the pinned dependencies of pyproject.toml and
# install the Debian packages they need (graphviz's dot, Mesa EGL for
# headless rendering) when those are missing.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
DEB_PACKAGES := graphviz libegl1 libegl-mesa0 libgl1-mesa-dri
OUT ?= out

.PHONY: mission test lint bench deb venv clean

mission: venv
	$(VENV)/bin/drake-quad mission --out $(OUT)/mission

test: venv lint
	MPLBACKEND=Agg $(PY) -m pytest -q

# The pinned linter (ruff, pyproject.toml [tool.ruff]).
lint: venv
	$(VENV)/bin/ruff check drake_quad tests

bench: venv
	$(VENV)/bin/drake-quad bench --out $(OUT)/bench

venv: deb $(STAMP)

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test,bench]'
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
	rm -rf $(OUT) $(VENV)
