# The two commands: `make demo` and `make test`. Both create .venv with nothing but Python 3.11+ and install
# what they need: the demo the `sim` and `servo` extras, the tests every extra but the bench.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
GL_PACKAGES := libegl1 libgl1-mesa-dri libopengl0
export MUJOCO_GL ?= egl

.PHONY: demo test test-fast docs bench gl clean

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(VENV)/.installed: $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install -q -e '.[dev,sim,servo,cluster,docs]'
	touch $@

# Headless rendering for the demo video needs Debian's EGL/Mesa libraries. As root with apt-get they are
# installed; otherwise the demo runs without the video and says so.
gl:
	@$(PY) -c "import ctypes.util, sys; sys.exit(0 if ctypes.util.find_library('EGL') else 1)" || \
	{ [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null && \
	  echo "installing $(GL_PACKAGES) for headless rendering" && \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $(GL_PACKAGES) >/dev/null; } || \
	echo "note: no EGL library; the demo video is skipped (apt-get install $(GL_PACKAGES))"

demo: $(VENV)/.installed gl
	$(BIN)/trajgen demo

test: $(VENV)/.installed
	$(BIN)/ruff check .
	$(BIN)/python -m pytest

# the inner loop: the tests not marked slow (under a minute)
test-fast: $(VENV)/.installed
	$(BIN)/python -m pytest -q -m "not slow"

# the Sphinx site: API reference from the docstrings, the guides, the bench tables; warnings are errors
docs: $(VENV)/.installed
	$(BIN)/python -m sphinx -W --keep-going -n -q -b html docs docs/_build/html

# the anchors the bench measures against (toppra, ruckig) are a bench extra, not runtime dependencies
$(VENV)/.bench: $(VENV)/.installed
	$(BIN)/python -m pip install -q -e '.[dev,bench]'
	touch $@

bench: $(VENV)/.bench
	$(BIN)/python bench/run.py $(PARTS)

clean:
	rm -rf $(VENV) out
