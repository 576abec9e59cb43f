# cablegym's task runner: `make help` lists the targets. The README, CI (.ci/run) and developers
# all go through it.
SHELL := /bin/bash
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.cablegym-installed
# The fuzz crate (its own workspace) is not part of the extension: editing it rebuilds nothing.
RUST_SOURCES := $(shell find rust -path rust/fuzz -prune -o \( -name '*.rs' -o -name Cargo.toml \) -print) \
	Cargo.toml Cargo.lock

.DEFAULT_GOAL := help

.PHONY: help
help: ## List the targets
	@grep -hE '^[a-zA-Z_-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  \033[1m%-12s\033[0m %s\n", $$1, $$2}'

$(STAMP): pyproject.toml $(RUST_SOURCES)
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[train,dev,clients,scale,rllib]"
	touch $@

.PHONY: setup
setup: $(STAMP) ## Create .venv, install the Python dependencies (with the clients extra that tests/test_clients.py runs and the scale and rllib extras, Ray and RLlib, that tests/test_ray.py runs) and build the Rust extension (release)

.PHONY: main
main: setup ## Set up, then run the main job (quick: 100 realistic-plant episodes per cell): results/report.md
	$(PY) -m agents.main --out results

.PHONY: main-full
main-full: setup ## The main job's full evaluation (1000 realistic-plant episodes per cell), then agents.report's tables
	$(PY) -m agents.main --full --out results
	$(PY) -m agents.report results

.PHONY: experiments
experiments: ## Print the seed's experiments table (Rust only)
	cargo run --release --quiet -p cablegym-core --bin experiments

.PHONY: test
test: setup lint test-rust test-python fuzz-test fuzz-ci ## Set up, then run every check: lints, cargo test, pytest, the fuzz crate's tests and a short fuzz pass

.PHONY: test-rust
test-rust: ## cargo test for the whole workspace (release: the physics tests simulate seconds)
	cargo test --release --workspace

.PHONY: test-python
test-python: setup ## pytest (warnings are errors)
	$(PY) -m pytest tests -q

.PHONY: lint
lint: setup ## rustfmt, clippy -D warnings, the core's rustdoc without warnings (broken links), ruff (lint and format), the .pyi stubs against the compiled module
	cargo fmt --all -- --check
	cargo clippy --workspace --all-targets --release -- -D warnings
	RUSTDOCFLAGS="-D warnings" cargo doc --release -p cablegym-core --no-deps
	$(VENV)/bin/ruff check envs agents tests
	$(VENV)/bin/ruff format --check envs agents tests
	$(PY) -m mypy.stubtest cablegym._core

.PHONY: fmt
fmt: ## Format Rust and Python sources
	cargo fmt --all
	$(VENV)/bin/ruff format envs agents tests

# The wheel: abi3 (one wheel for CPython >= 3.11, pyo3's abi3-py311), built by maturin in release
# and installed with pip into a fresh venv with only its own dependencies (numpy, gymnasium,
# matplotlib), where .ci/wheel_smoke.py makes an env, steps it and the vector env, simulates and
# runs an experiment.
WHEEL_DIR ?= dist
WHEEL_VENV ?= $(WHEEL_DIR)/venv
MATURIN ?= $(VENV)/bin/maturin

.PHONY: wheel
wheel: ## Build the release wheel (abi3, CPython >= 3.11) into WHEEL_DIR (dist/)
	@test -x $(MATURIN) || { test -x $(PY) || $(PYTHON) -m venv $(VENV); $(PY) -m pip install --quiet "maturin>=1.7,<2"; }
	rm -f $(WHEEL_DIR)/cablegym-*.whl
	$(MATURIN) build --release --out $(WHEEL_DIR)

.PHONY: wheel-test
wheel-test: wheel ## Build the wheel, pip-install it into a clean venv and smoke-test it there
	rm -rf $(WHEEL_VENV)
	$(PYTHON) -m venv $(WHEEL_VENV)
	$(WHEEL_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(WHEEL_VENV)/bin/python -m pip install --quiet $(WHEEL_DIR)/cablegym-*-cp311-abi3-*.whl  # abi3 or no wheel
	cd $(WHEEL_VENV) && bin/python $(CURDIR)/.ci/wheel_smoke.py

.PHONY: bench
bench: setup ## Criterion benchmarks of the core and the Python throughput benchmark
	cargo bench -p cablegym-core
	$(PY) -m cablegym.bench

.PHONY: bench-train
bench-train: setup ## Training throughput of agents.train (PPO, SAC) and its shares (env, inference, normalisation, updates): results/bench_train.md
	$(PY) -m agents.bench --out results/bench_train.md

.PHONY: soak
soak: setup ## Soak test: 1e8 robot-steps of 1024 robots; fails on RSS growth or non-finite values (SOAK_ARGS=...)
	$(PY) -m cablegym.soak $(SOAK_ARGS)

# cargo fuzz (libFuzzer) on the stable toolchain. The targets run without a sanitizer (the core
# has no unsafe code: a crash is a panic or a failed property), which stable builds as is.
# AddressSanitizer needs the nightly-only -Zsanitizer, which stable takes with RUSTC_BOOTSTRAP=1:
#   RUSTC_BOOTSTRAP=1 cargo fuzz run --fuzz-dir rust/fuzz batch_step
FUZZ_DIR := rust/fuzz
FUZZ_TARGETS := params batch_step simulate
FUZZ_SHORT_S ?= 20
FUZZ_LONG_S ?= 600
FUZZ_CI_RUNS ?= 3000
FUZZ_MANIFEST := --manifest-path $(FUZZ_DIR)/Cargo.toml

.PHONY: fuzz-test
fuzz-test: ## Fuzz crate on stable: fmt, clippy, replay the seed corpora and the findings' tests
	cargo fmt $(FUZZ_MANIFEST) -- --check
	cargo clippy $(FUZZ_MANIFEST) --all-targets --release -- -D warnings
	cargo test $(FUZZ_MANIFEST) --release --no-fail-fast

.PHONY: fuzz-short
fuzz-short: ## Replay the seed corpora, then run each fuzz target for FUZZ_SHORT_S (20) s (CI runs fuzz-ci)
	cargo test $(FUZZ_MANIFEST) --release --test replay
	$(MAKE) --no-print-directory fuzz-run FUZZ_LIMIT=-max_total_time=$(FUZZ_SHORT_S)

.PHONY: fuzz-ci
fuzz-ci: ## A short, reproducible fuzz pass for CI: FUZZ_CI_RUNS (3000) inputs per target, seed 1
	$(MAKE) --no-print-directory fuzz-run FUZZ_LIMIT="-runs=$(FUZZ_CI_RUNS) -seed=1"

.PHONY: fuzz
fuzz: ## Run each fuzz target for FUZZ_LONG_S (600) s
	$(MAKE) --no-print-directory fuzz-run FUZZ_LIMIT=-max_total_time=$(FUZZ_LONG_S)

# New inputs go to $(FUZZ_DIR)/target/corpus/<target> (ignored); the committed seeds are read only.
# Crashes land in $(FUZZ_DIR)/artifacts/<target>/ (ignored); `cargo fuzz fmt` prints one.
.PHONY: fuzz-run
fuzz-run:
	@command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked
	@failed=; for t in $(FUZZ_TARGETS); do \
		mkdir -p $(FUZZ_DIR)/target/corpus/$$t; \
		echo "== fuzz $$t ($(FUZZ_LIMIT))"; \
		cargo fuzz run --fuzz-dir $(FUZZ_DIR) --sanitizer none $$t \
			$(FUZZ_DIR)/target/corpus/$$t $(FUZZ_DIR)/corpus/$$t -- \
			$(FUZZ_LIMIT) -timeout=10 -print_final_stats=1 || failed="$$failed $$t"; \
	done; \
	if [ -n "$$failed" ]; then echo "fuzz targets that crashed:$$failed (see $(FUZZ_DIR)/artifacts/)"; exit 1; fi

.PHONY: clean
clean: ## Remove build outputs, the virtual environment and results
	cargo clean
	rm -rf $(VENV) results runs dist envs/cablegym/_core*.so
