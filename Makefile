# The two commands of the README: `make demo` runs the main job, `make test` runs every test.
CARGO ?= cargo

.PHONY: demo test python mujoco tools book render-libs franka-sim

demo: mujoco
	$(CARGO) run --release -p tact -- demo

# The Rust tests (the franka-sim environment first: tact-franka's and `tact run`'s tests start its
# servers on loopback), the quickstart run to its end, the book built, then the Python package built
# into .venv/ and its pytest suite (scripts/python-env).
test: mujoco tools render-libs franka-sim
	$(CARGO) test --release --workspace
	$(CARGO) run --release --example quickstart
	mdbook build docs
	scripts/python-env

# The Python package alone: build it into .venv/ and run its tests.
python: mujoco
	scripts/python-env

mujoco:
	scripts/fetch-mujoco

tools:
	scripts/ensure-tools

# The book (docs/, mdBook) into target/book/.
book: tools
	mdbook build docs

# EGL with Mesa's software renderer and ffmpeg, for `tact render` and its tests, and Xvfb with the X
# libraries MuJoCo's viewer opens, for the `tact simulate --view` test (docs/rendering.md).
render-libs:
	scripts/ensure-render --view

# franka-sim (PyPI), the Franka protocol's simulator, in .venv-franka-sim/ (docs/franka.md).
franka-sim:
	scripts/franka-sim-env
