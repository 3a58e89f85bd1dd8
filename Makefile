# flexdae — make targets. `make help` lists them.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
SPECS := $(sort $(wildcard robot-specs/*.yaml))

.PHONY: help venv generate generate-all remove import-ur5 check-generated python c-lib check-c-header test lint demo demo-industrial bench bench-million bench-preview bench-peer bench-horizon-peer

help:
	@echo "make generate ROBOT=robot-specs/<name>.yaml   regenerate one robot crate into generated/<name>/"
	@echo "make generate-all                              regenerate every robot in robot-specs/"
	@echo "make remove ROBOT=<name>                       remove a generated robot (not one of robot-specs/) and its registry entry"
	@echo "make check-generated                           regenerate into a scratch folder and diff with generated/"
	@echo "make python [PROFILE=debug]                    the Python package flexdae into .venv (then: .venv/bin/python -c 'import flexdae')"
	@echo "make c-lib ROBOT=<name>                        a generated robot's C library and header (target/c/<name>/)"
	@echo "make check-c-header                            rewrite the paper robot's C header and diff with capi/include/"
	@echo "make demo                                      the paper's simulation example (out/paper/)"
	@echo "make demo-industrial                           a non-minimum-phase 6-axis robot under stable inversion (out/industrial/)"
	@echo "make test                                      the whole test suite (what CI runs)"
	@echo "make bench                                     criterion benchmarks of every generated robot"
	@echo "make bench-million                             one million feedforward steps, each timed (out/million/report.json)"
	@echo "make bench-preview [EXPERIMENT=..]             the preview solver's step over demo-industrial's circle (or an industrial6 experiment's), five runs"
	@echo "make bench-peer [SPEC=..] [TOL=..]             flexdae's step beside CasADi's fast_newton in C"
	@echo "make bench-horizon-peer SPEC=.. REFERENCE=..   flexdae's noncausal solve beside CasADi's newton on the same window"

# The Python environment of the code generator, from pinned requirements.
$(VENV)/.installed: codegen/requirements.txt
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --disable-pip-version-check -r codegen/requirements.txt
	touch $@

venv: $(VENV)/.installed

generate: venv
	@if [ -z "$(ROBOT)" ]; then echo "usage: make generate ROBOT=robot-specs/<name>.yaml" >&2; exit 2; fi
	codegen/generate.sh "$(ROBOT)" generated

generate-all: venv
	@for spec in $(SPECS); do codegen/generate.sh "$$spec" generated || exit 1; done

# A generated robot out of generated/ and its registry (the ones of
# robot-specs/ stay: the tests and demos use them).
remove:
	@if [ -z "$(ROBOT)" ]; then echo "usage: make remove ROBOT=<name>" >&2; exit 2; fi
	@if [ -f "robot-specs/$(ROBOT).yaml" ]; then echo "$(ROBOT) is a robot of robot-specs/: the tests and demos use it" >&2; exit 2; fi
	cargo run --quiet --release -p flexdae-emit -- --remove "$(ROBOT)" --out generated

# Robot descriptions of example-robot-data (PyPI, installed into the venv).
ROBOT_DESCRIPTIONS = $$($(VENV)/bin/python -c "import pathlib, pinocchio; print(pathlib.Path(pinocchio.__file__).parents[4] / 'share/example-robot-data/robots')")

# robot-specs/ur5.yaml: the UR5's URDF with the gearboxes of robot-specs/overlays/ur5.yaml.
import-ur5: venv
	cargo run --quiet --release -p flexdae -- import-urdf $(ROBOT_DESCRIPTIONS)/ur_description/urdf/ur5_robot.urdf --elasticity robot-specs/overlays/ur5.yaml --out robot-specs/ur5.yaml

# Generated crates are checked in: regenerating every spec must reproduce them byte for byte.
check-generated: venv
	@scratch=$$(mktemp -d); trap 'rm -rf "$$scratch"' EXIT; \
	for spec in $(SPECS); do codegen/generate.sh "$$spec" "$$scratch" > /dev/null || exit 1; done; \
	if diff -r -u generated "$$scratch"; then echo "generated/ is up to date with robot-specs/"; \
	else echo "generated/ is stale: run 'make generate-all' and commit the result" >&2; exit 1; fi

# Hand-written crates only: the generated ones are formatted by the emitter (prettyplease).
FORMATTED := -p flexdae-model -p flexdae-spec -p flexdae-urdf -p flexdae-solver -p flexdae-inversion -p flexdae-capi -p flexdae-python -p flexdae-sim -p flexdae -p flexdae-emit -p flexdae-tests -p flexdae-benches

lint: venv
	cargo fmt --check $(FORMATTED)
	$(VENV)/bin/ruff check codegen benches/peer python
	cargo clippy --workspace --all-targets --quiet -- -D warnings

# The Python package flexdae (python/: PyO3, built by maturin) into the
# project's environment; PROFILE=debug builds faster and runs slower.
python: venv
	$(VENV)/bin/maturin build $(if $(filter debug,$(PROFILE)),,--release) --quiet -i $(VENV)/bin/python -m python/Cargo.toml -o target/wheels
	$(VENV)/bin/pip install --quiet --force-reinstall --no-deps target/wheels/flexdae-0.1.0-*.whl

# The C library of one generated robot (capi/, codegen/emit/src/c_api.rs):
# target/c/<name>/include/flexdae_<name>.h (cbindgen) and lib/ (static and shared).
c-lib:
	@if [ -z "$(ROBOT)" ] || [ ! -f "generated/$(ROBOT)/robot.json" ]; then echo "usage: make c-lib ROBOT=<name>, a robot of generated/" >&2; exit 2; fi
	cargo run --quiet --release -p flexdae-emit -- --c-api generated/$(ROBOT) --out target/c/$(ROBOT)
	cp Cargo.lock target/c/$(ROBOT)/crate/Cargo.lock
	cargo build --release --manifest-path target/c/$(ROBOT)/crate/Cargo.toml --target-dir target
	mkdir -p target/c/$(ROBOT)/lib
	cp target/release/libflexdae_$(ROBOT).a target/release/libflexdae_$(ROBOT).so target/c/$(ROBOT)/lib/
	@echo "target/c/$(ROBOT)/include/flexdae_$(ROBOT).h, lib/libflexdae_$(ROBOT).a, lib/libflexdae_$(ROBOT).so"

# The checked-in header of the paper robot's C library is what cbindgen writes now.
check-c-header:
	@scratch=$$(mktemp -d); trap 'rm -rf "$$scratch"' EXIT; \
	cargo run --quiet -p flexdae-emit -- --c-api generated/planar5dof --out "$$scratch" > /dev/null || exit 1; \
	if diff -u capi/include/flexdae_planar5dof.h "$$scratch/include/flexdae_planar5dof.h"; then echo "capi/include/flexdae_planar5dof.h is up to date"; \
	else echo "capi/include/flexdae_planar5dof.h is stale: make c-lib ROBOT=planar5dof and copy its header there" >&2; exit 1; fi

test: venv
	$(VENV)/bin/python -m pytest -q codegen/tests
	$(MAKE) --no-print-directory check-generated
	$(MAKE) --no-print-directory check-c-header
	$(MAKE) --no-print-directory lint
	cargo test --quiet --doc -p flexdae-tests
	cargo nextest run --workspace --no-fail-fast
	$(MAKE) --no-print-directory python PROFILE=debug
	$(VENV)/bin/python -m pytest -q python/tests

# The main job: the paper's Section IX example (table, out/paper/results.json, CSV, SVG plots).
demo:
	cargo run --release -p flexdae -- demo --experiment experiments/paper.yaml --out out/paper

# A non-minimum-phase 6-axis robot: noncausal and preview stable inversion, causal feedforward, PID alone.
demo-industrial:
	cargo run --release -p flexdae -- demo-industrial --experiment experiments/industrial.yaml --out out/industrial

bench:
	cargo bench -p flexdae-benches

# One million consecutive steps (500 s of the paper's circle, turned 1591
# times) at BDF 1 and 4: per block of 100 000 steps the step-time median,
# p99.9 and maximum, the constraint residual, torques and resident memory.
bench-million:
	cargo bench -p flexdae-benches --bench million_steps

# The preview solver's step over the whole circle of demo-industrial (or of
# the industrial6 experiment file EXPERIMENT), five runs: per run the median,
# p99 and maximum, and the maximum of each sample's fastest run.
bench-preview:
	cargo bench -p flexdae-benches --bench preview_steps

# flexdae's backward-Euler step beside the same step built with CasADi's
# fast_newton rootfinder, generated to C and compiled -O3 -march=native, on the
# same trajectory; prints both times (alternating rounds), the ratios and how
# far the torques differ.
SPEC ?= robot-specs/planar5dof.yaml
TOL ?= 1e-16
bench-peer: venv
	cargo build --quiet --release -p flexdae
	@mkdir -p out/peer
	./target/release/flexdae bench --spec $(SPEC) --h 0.0005 --order 1 --steps 1000 --tolerance $(TOL) --repeats 1 --export out/peer > /dev/null
	cd out/peer && ../../.venv/bin/python ../../benches/peer/casadi_peer.py --spec $(abspath $(SPEC)) --dir . --h 0.0005 \
		--flexdae $(abspath target/release/flexdae) --tolerance $(TOL)

# flexdae's noncausal (whole-window) solve beside the same system in CasADi,
# solved by its newton rootfinder (sparse Jacobian and LU), with boundary
# conditions it derives itself; alternating rounds, times and position
# difference as JSON. REFERENCE: a t,z1..zM CSV at h = 0.5 ms.
bench-horizon-peer: venv
	@if [ -z "$(REFERENCE)" ]; then echo "usage: make bench-horizon-peer SPEC=robot-specs/<robot>.yaml REFERENCE=Z.csv" >&2; exit 2; fi
	cargo build --quiet --release -p flexdae
	$(VENV)/bin/python benches/peer/casadi_horizon_peer.py --spec $(SPEC) --reference $(REFERENCE) --h 0.0005 \
		--flexdae target/release/flexdae --out out/horizon-peer
