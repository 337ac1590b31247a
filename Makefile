# The two commands of the README: `make demo` runs the main job, `make test` runs every test.
CARGO ?= cargo

.PHONY: demo test python mujoco tools render-libs

demo: mujoco
	$(CARGO) run --release -p tact -- demo

# The Rust tests, then the Python package built into .venv/ and its pytest suite (scripts/python-env).
test: mujoco tools render-libs
	$(CARGO) test --release --workspace
	scripts/python-env

# The Python package alone: build it into .venv/ and run its tests.
python: mujoco
	scripts/python-env

mujoco:
	scripts/fetch-mujoco

tools:
	scripts/ensure-tools

# EGL with Mesa's software renderer and ffmpeg, for `tact render` and its tests (docs/rendering.md).
render-libs:
	scripts/ensure-render
