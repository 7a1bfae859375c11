# symgrasp: every install step lives here. `make run` and `make test` work on a fresh
# Debian machine with Python 3.11; they create .venv and install into it when needed.
SHELL := /bin/bash
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl

.PHONY: run test test-all bench figures lint sysdeps clean

# Off-screen rendering needs EGL and Mesa's software rasteriser. Install them with
# apt-get when they are missing and we may (root); otherwise say what to install.
sysdeps:
	@if ! ldconfig -p | grep -q 'libEGL.so.1' || ! ls /usr/lib/*/dri/swrast_dri.so >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libegl1 libgl1-mesa-dri libgles2; \
	  else echo "symgrasp: off-screen rendering needs: sudo apt-get install libegl1 libgl1-mesa-dri" >&2; fi; \
	fi

$(STAMP): pyproject.toml Makefile
	@$(MAKE) --no-print-directory sysdeps
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev,ray]'
	@touch $(STAMP)

# One headless episode on the default object (the paper's egg): video and JSON record.
run: $(STAMP)
	$(VENV)/bin/symgrasp episode --video out/episode.mp4 --record out/episode.json

# pytest exits 5 when it collects no test: that is a failure here, never green.
test: $(STAMP)
	@$(PY) -m pytest -q; rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "make test: pytest collected no tests" >&2; exit 1; fi; exit $$rc

test-all: $(STAMP)
	@$(PY) -m pytest -q -m ''; rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "make test-all: pytest collected no tests" >&2; exit 1; fi; exit $$rc

bench: $(STAMP)
	$(VENV)/bin/symgrasp bench

figures: $(STAMP)
	$(VENV)/bin/symgrasp figures

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

clean:
	rm -rf $(VENV) out build *.egg-info
