# One-command set-up, demo, tests and benchmarks. See README.md.
SHELL := /bin/bash
CARGO ?= cargo
OUT ?= out

# Debian packages the project needs: IPOPT (with MUMPS), libclang for bindgen,
# g++ for ipopt-sys's small C++ session shim, pkg-config to find IPOPT,
# Chromium for the report's rendering test, Slurm (controller and node
# daemon) for the job-array test of `wip batch`, Python with venv for the
# Python package (crates/wip-py).
DEB_PACKAGES := coinor-libipopt-dev libclang-dev g++ pkg-config chromium slurm-wlm python3-venv

# The Python package's virtual environment: maturin, NumPy and pytest (crates/wip-py/requirements.txt).
VENV ?= .venv
PY_REQUIREMENTS := crates/wip-py/requirements.txt
# Build the extension into the venv (editable: python/wip is imported from the tree).
# PyO3's build script reads the interpreter and the venv: the test build and
# maturin see the same ones, so the extension reuses the test build's PyO3.
PY_SIGNATURE = cpython-$(shell python3 -c 'import sys; print("%d.%d" % sys.version_info[:2])')-64bit
PY_BUILD_ENV = PYO3_PYTHON="$(abspath $(VENV))/bin/python" VIRTUAL_ENV="$(abspath $(VENV))" PYO3_ENVIRONMENT_SIGNATURE="$(PY_SIGNATURE)"
MATURIN_DEVELOP = PATH="$(abspath $(VENV))/bin:$$PATH" $(PY_BUILD_ENV) $(VENV)/bin/maturin develop --release --quiet -m crates/wip-py/Cargo.toml
PYTEST = $(VENV)/bin/python -m pytest -p no:cacheprovider -q crates/wip-py/tests

.PHONY: setup debian-packages venv python demo test bench lint fmt clean

## setup: install the missing Debian packages and make the Python venv (a quick no-op when all are there)
setup: debian-packages venv

debian-packages:
	@missing=""; for p in $(DEB_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "setup: installing$$missing"; \
	  SUDO=""; [ "$$(id -u)" -ne 0 ] && SUDO=sudo; \
	  $$SUDO apt-get update && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y $$missing; \
	else echo "setup: all system packages present"; fi

## venv: the Python virtual environment .venv with the package's requirements (pip; a no-op when they are in)
venv: debian-packages
	@[ -x $(VENV)/bin/python ] || { echo "setup: making $(VENV)"; python3 -m venv $(VENV); }
	@if cmp -s $(PY_REQUIREMENTS) $(VENV)/requirements.installed; then \
	  echo "setup: $(VENV) has the Python requirements"; \
	else \
	  echo "setup: installing the Python requirements into $(VENV)"; \
	  $(VENV)/bin/python -m pip install --quiet -r $(PY_REQUIREMENTS) && \
	  cp $(PY_REQUIREMENTS) $(VENV)/requirements.installed; \
	fi

## python: build the Python package `wip` into .venv (then: .venv/bin/python -c "import wip")
python: setup
	$(MATURIN_DEVELOP)

## demo: the paper's task end to end (plan, replay, track, pendulum study, reports under out/)
demo: setup
	$(CARGO) build --release --bin wip
	bash scripts/demo.sh $(OUT)

## test: the whole test suite (unit, integration, doc tests, the Python package's pytest suite) plus lint checks
test: setup
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings
	RUSTDOCFLAGS="-D warnings" $(CARGO) doc --workspace --no-deps --quiet
	$(PY_BUILD_ENV) $(CARGO) test --workspace --release
	$(MATURIN_DEVELOP)
	$(PYTEST)

## bench: every bench target of the workspace and the nmpc closed-loop table,
## saved under out/bench/ and rendered into docs/PERFORMANCE.md (scripts/performance.py).
## CRITERION_ARGS="--warm-up-time 0.5 --measurement-time 2" shortens criterion's runs.
CRITERION_ARGS ?=
bench: setup
	$(CARGO) build --release --bin wip
	CRITERION_ARGS="$(CRITERION_ARGS)" python3 scripts/performance.py run $(OUT)
	python3 scripts/performance.py render $(OUT)
	@echo; echo "== The Python call's overhead over the Rust solve (paper task)"
	$(MATURIN_DEVELOP)
	$(VENV)/bin/python crates/wip-py/benches/overhead.py

lint:
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings

fmt:
	$(CARGO) fmt --all

clean:
	$(CARGO) clean
	rm -rf $(OUT) $(VENV) crates/wip-py/python/wip/*.so

## fuzz: run each fuzz target for FUZZ_SECONDS (cargo-fuzz on the stable toolchain via RUSTC_BOOTSTRAP)
FUZZ_SECONDS ?= 60
FUZZ_TARGETS := spec scenario plan_file kkt plot batch_documents
fuzz: setup
	@command -v cargo-fuzz >/dev/null || $(CARGO) install cargo-fuzz --locked
	@for t in $(FUZZ_TARGETS); do \
	  mkdir -p $(OUT)/fuzz/$$t; \
	  echo "fuzz: $$t for $(FUZZ_SECONDS) s"; \
	  RUSTC_BOOTSTRAP=1 $(CARGO) fuzz run -O $$t $(OUT)/fuzz/$$t fuzz/corpus/$$t -- \
	    -max_total_time=$(FUZZ_SECONDS) -timeout=10 -rss_limit_mb=4096 -max_len=8192 || exit 1; \
	done

## valgrind: the IPOPT bindings, the built-in KKT solver and the safe layer under valgrind memcheck (errors fail the run)
valgrind: setup
	bash scripts/valgrind-tests.sh ipopt-sys ipopt-kkt ipopt
