# flexdae — make targets. `make help` lists them.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
SPECS := $(sort $(wildcard robot-specs/*.yaml))

.PHONY: help venv generate generate-all check-generated test lint demo

help:
	@echo "make generate ROBOT=robot-specs/<name>.yaml   regenerate one robot crate into generated/<name>/"
	@echo "make generate-all                              regenerate every robot in robot-specs/"
	@echo "make check-generated                           regenerate into a scratch folder and diff with generated/"
	@echo "make demo                                      the main job (see README, Status)"
	@echo "make test                                      the whole test suite (what CI runs)"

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

# Generated crates are checked in: regenerating every spec must reproduce them byte for byte.
check-generated: venv
	@scratch=$$(mktemp -d); trap 'rm -rf "$$scratch"' EXIT; \
	for spec in $(SPECS); do codegen/generate.sh "$$spec" "$$scratch" > /dev/null || exit 1; done; \
	if diff -r -u generated "$$scratch"; then echo "generated/ is up to date with robot-specs/"; \
	else echo "generated/ is stale: run 'make generate-all' and commit the result" >&2; exit 1; fi

lint:
	cargo clippy --workspace --all-targets --quiet -- -D warnings

test: venv
	$(VENV)/bin/python -m pytest -q codegen/tests
	$(MAKE) --no-print-directory check-generated
	$(MAKE) --no-print-directory lint
	cargo test --quiet --doc -p flexdae-tests
	cargo nextest run --workspace --no-fail-fast

# Until the feedforward solver lands: the paper's robot at its linearisation point
# (Section III-B: q_y1 = q_m1 = 0, q_y2 = q_m2 = 0.3, q_y3 = 0), at rest.
demo:
	@mkdir -p out
	@echo '{"states": [{"q_a": [0, 0.3, 0], "q_m": [0, 0.3], "v_a": [0, 0, 0], "v_m": [0, 0], "a_a": [0, 0, 0]}]}' > out/linearisation-point.json
	cargo run --quiet --release -p flexdae -- eval --spec robot-specs/planar5dof.yaml --states out/linearisation-point.json
