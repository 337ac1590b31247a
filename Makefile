# The two commands of the README: `make demo` runs the main job, `make test` runs every test.
CARGO ?= cargo

.PHONY: demo test mujoco tools

demo: mujoco
	$(CARGO) run --release -p tact -- demo

test: mujoco tools
	$(CARGO) test --release --workspace

mujoco:
	scripts/fetch-mujoco

tools:
	scripts/ensure-tools
