# Python side: the sphwall package (bindings/) in a project-local virtualenv.
# Included by the top-level Makefile.
#
#   make setup         create .venv and install sphwall (editable, with test extras)
#   make test-python   run the Python tests (tests/python) in .venv
#   make clean-python  remove .venv and the built extension

PYTHON    ?= python3
VENV      := .venv
VPY       := $(VENV)/bin/python
PY_TOOLS  := $(VENV)/.sphwall-tools
# The stamp is newer than everything the installed package was built from.
# The extension compiles libsph/src/*.c and reads the public header, and an
# editable install does not rebuild it by itself: any change reinstalls.
PY_STAMP  := $(VENV)/.sphwall-installed
PY_DEPS   := pyproject.toml setup.py bindings/sphwall_build.py mk/flags.mk \
             $(wildcard libsph/src/*.c libsph/src/*.h libsph/include/sph/*.h)

.PHONY: setup test-python report clean-python

setup: $(PY_STAMP)

# The build requirements, once per venv: the install below builds with them
# (--no-build-isolation) instead of fetching them anew on every rebuild.
$(PY_TOOLS):
	$(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install --quiet --upgrade pip "setuptools>=64" wheel "cffi>=1.15"
	touch $@

# Each editable install compiles the extension in a fresh temporary folder,
# so the C sources are always recompiled here.
$(PY_STAMP): $(PY_DEPS) $(PY_TOOLS)
	$(VPY) -m pip install --quiet --no-build-isolation -e ".[test]"
	touch $@

test-python: setup
	$(VPY) -m pytest -q tests/python

test: test-python

clean-python:
	rm -rf $(VENV) bindings/sphwall/_sph*.so bindings/*.egg-info build/cffi
