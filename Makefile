# symgrasp: every install step lives here. `make run` and `make test` work on a fresh
# Debian machine with Python 3.11; they create .venv and install into it when needed.
SHELL := /bin/bash
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
export MUJOCO_GL ?= egl
export PYOPENGL_PLATFORM ?= egl

.PHONY: run test test-all test-latest lock bench figures lint sysdeps clean

# Off-screen rendering needs EGL and Mesa's software rasteriser. Install them with
# apt-get when they are missing and we may (root); otherwise say what to install.
sysdeps:
	@if ! ldconfig -p | grep -q 'libEGL.so.1' || ! ls /usr/lib/*/dri/swrast_dri.so >/dev/null 2>&1; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libegl1 libgl1-mesa-dri libgles2; \
	  else echo "symgrasp: off-screen rendering needs: sudo apt-get install libegl1 libgl1-mesa-dri" >&2; fi; \
	fi

# Every dependency, transitive ones and the extras included, at the exact version of
# requirements.lock (made by `make lock` from pyproject.toml's ranges); then the project
# itself with --no-deps, so nothing outside the lock is ever resolved.
LOCK := requirements.lock
UV_VERSION := $(shell sed -n 's/^uv==//p' $(LOCK))
LOCK_ARGS := --python-version 3.11 --python-platform x86_64-unknown-linux-gnu --extra dev --extra ray

$(STAMP): pyproject.toml $(LOCK) Makefile
	@$(MAKE) --no-print-directory sysdeps
	$(PYTHON) -m venv --clear $(VENV)
	$(PY) -m pip install -q --no-deps -r $(LOCK)
	$(PY) -m pip install -q --no-deps --no-build-isolation -e .
	$(PY) -m pip check
	@touch $(STAMP)

# Regenerate the lock from pyproject.toml's ranges. uv keeps every pin that still fits the
# ranges (the existing lock is its preference), so with nothing changed the file is the same;
# `make lock UPGRADE=1` moves every pin to the newest release the ranges allow.
lock:
	@test -x $(VENV)/bin/uv || { $(PYTHON) -m venv $(VENV) && $(PY) -m pip install -q "uv==$(UV_VERSION)"; }
	$(VENV)/bin/uv pip compile pyproject.toml $(LOCK_ARGS) --quiet --custom-compile-command "make lock" \
	  $(if $(UPGRADE),--upgrade) --output-file $(LOCK)

# Tomorrow's release seen first: a throwaway venv with the newest release of every
# dependency (no lock), running the fast suite; its result (date, pass/fail, every version
# that differs from the lock) printed and kept in out/test-latest.txt.
test-latest:
	@$(MAKE) --no-print-directory sysdeps
	rm -rf .venv-latest && $(PYTHON) -m venv .venv-latest
	.venv-latest/bin/pip install -q --upgrade pip setuptools
	.venv-latest/bin/pip install -q --upgrade -e '.[dev]'
	@mkdir -p out; rc=0; .venv-latest/bin/python -m pytest -q > out/test-latest.log 2>&1 || rc=$$?; \
	.venv-latest/bin/python .ci/lock_diff.py $(LOCK) "$$rc" "$$(tail -1 out/test-latest.log)" \
	  | tee out/test-latest.txt; rm -rf .venv-latest; [ $$rc -eq 0 ]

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
