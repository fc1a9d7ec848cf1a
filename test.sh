#!/usr/bin/env bash
# Installs what the tests need and runs every Rust and Python test.
# Usage: ./test.sh        (from the repository root; works on a fresh machine)
set -euo pipefail
cd "$(dirname "$0")"
# Each step is stamped with the time of day, so a CI log shows where the minutes go.
step() { echo "== $(date +%T) $*"; }

step "installing test dependencies"
if command -v apt-get >/dev/null 2>&1 && ! command -v ccx >/dev/null 2>&1; then
  # CalculiX (ccx) regenerates the FE fixtures; installed so a fresh machine matches CI.
  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq calculix-ccx >/dev/null) \
    || echo "warning: could not install calculix-ccx"
fi
python3 -m pip install -q --upgrade pip >/dev/null 2>&1 || true
# SciPy and python-control pinned: tests/python/test_peer_suites.py runs their own test files
# and counts pass / not applicable per case, so the counts need these exact versions.
python3 -m pip install -q "pytest>=7" "numpy>=1.21" "scipy==1.17.1" "control==0.10.2" "pyuff>=2.4" "matplotlib>=3.5" "maturin>=1.5,<2.0" "dask[distributed]>=2022.1"

# The interop tests (Rust and Python) must fail, not skip, when pyuff or numpy is missing.
export MODALSPACE_REQUIRE_PYUFF=1
# The Dask robustness test (a LocalCluster with two worker processes) must fail, not skip, without dask.
export MODALSPACE_REQUIRE_DASK=1

step "cargo fmt --check"
cargo fmt --all -- --check

step "cargo clippy -D warnings"
cargo clippy --workspace --all-targets -- -D warnings

step "cargo doc --no-deps (warnings denied)"
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --workspace --quiet

step "cargo build --no-default-features (modal-core as no_std, no alloc)"
cargo build -p modal-core --no-default-features
cargo build -p modal-runtime
cargo build -p modal-runtime --features nalgebra
cargo test -p modal-runtime --features nalgebra

step "modal-runtime for a bare-metal target (thumbv7em-none-eabihf, Cortex-M4F/M7)"
# The target's core library comes from rustup; where it cannot be installed the
# build is skipped with a warning (the host no_std builds above still ran).
if rustup target add thumbv7em-none-eabihf; then
  cargo build -p modal-runtime --target thumbv7em-none-eabihf
  cargo build -p modal-runtime --target thumbv7em-none-eabihf --features nalgebra
else
  echo "warning: rustup could not install thumbv7em-none-eabihf: the bare-metal build is skipped"
fi

step "cargo test"
cargo test --workspace

step "the Rust quick start (crates/modal-core/examples/quickstart.rs)"
# The binary `cargo test` built (examples build with the tests): `cargo run -p modal-core`
# alone would resolve other features and rebuild modal-core (3.8 min on CI).
"${CARGO_TARGET_DIR:-target}/debug/examples/quickstart"

step "the Rust firmware quick start (crates/modal-runtime/examples/firmware.rs)"
"${CARGO_TARGET_DIR:-target}/debug/examples/firmware"

step "cargo package (the published crates; modal-cli verified against the packaged modal-core)"
# In a target dir of its own, emptied first, and without the sources cargo unpacked from
# its temporary registry last time: cargo never rebuilds or re-unpacks a registry crate of
# an unchanged version, so a verify left from an earlier run would check modal-cli against
# a stale modal-core. No debuginfo: the verify builds only need to compile.
rm -rf target/package-check "${CARGO_HOME:-$HOME/.cargo}"/registry/src/-*/modal-[cr]*-[0-9]*
CARGO_PROFILE_DEV_DEBUG=0 cargo package -p modal-runtime -p modal-core -p modal-cli --allow-dirty --target-dir target/package-check

step "pip install . (the Python package and the modalspace command)"
python3 -m pip install -q .

step "release-only tests (CARE on modal systems at n = 100 and 400 and CAREX 4.4, too slow unoptimised)"
cargo test --release -p modal-core --test carex

step "pytest"

python3 -m pytest -q tests

# python-control answers some oracle calls through slycot when it is importable (many of its
# users have it), with other round-off: the tests that use python-control run once more with
# slycot installed, in a venv of their own on top of this environment.
step "pytest of the python-control oracles, with slycot"
rm -rf target/venv-slycot
python3 -m venv --system-site-packages target/venv-slycot
target/venv-slycot/bin/python -m pip install -q "slycot>=0.5"
target/venv-slycot/bin/python -c "import slycot, control, modalspace"
target/venv-slycot/bin/python -m pytest -q $(grep -l "^import control" tests/python/test_*.py)
step "done"
