# cablegym's task runner: `make help` lists the targets. The README, CI (.ci/run) and developers
# all go through it.
SHELL := /bin/bash
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.cablegym-installed
RUST_SOURCES := $(shell find rust -name '*.rs' -o -name Cargo.toml) Cargo.toml Cargo.lock

.DEFAULT_GOAL := help

.PHONY: help
help: ## List the targets
	@grep -hE '^[a-zA-Z_-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  \033[1m%-12s\033[0m %s\n", $$1, $$2}'

$(STAMP): pyproject.toml $(RUST_SOURCES)
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[train,dev]"
	touch $@

.PHONY: setup
setup: $(STAMP) ## Create .venv, install the Python dependencies and build the Rust extension (release)

.PHONY: main
main: setup ## Set up, then run the main job: the seed's experiments and the residual-vs-SMC report in results/
	$(PY) -m agents.main --out results

.PHONY: experiments
experiments: ## Print the seed's experiments table (Rust only)
	cargo run --release --quiet -p cablegym-core --bin experiments

.PHONY: test
test: setup lint test-rust test-python ## Set up, then run every check: lints, cargo test, pytest

.PHONY: test-rust
test-rust: ## cargo test for the whole workspace (release: the physics tests simulate seconds)
	cargo test --release --workspace

.PHONY: test-python
test-python: setup ## pytest (warnings are errors)
	$(PY) -m pytest tests -q

.PHONY: lint
lint: setup ## rustfmt, clippy -D warnings, ruff, and the .pyi stubs against the compiled module
	cargo fmt --all -- --check
	cargo clippy --workspace --all-targets --release -- -D warnings
	$(VENV)/bin/ruff check envs agents tests
	$(PY) -m mypy.stubtest cablegym._core

.PHONY: fmt
fmt: ## Format Rust and Python sources
	cargo fmt --all
	$(VENV)/bin/ruff format envs agents tests

.PHONY: bench
bench: setup ## Criterion benchmarks of the core and the Python throughput benchmark
	cargo bench -p cablegym-core
	$(PY) -m cablegym.bench

.PHONY: clean
clean: ## Remove build outputs, the virtual environment and results
	cargo clean
	rm -rf $(VENV) results runs envs/cablegym/_core*.so
