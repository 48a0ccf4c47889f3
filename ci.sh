#!/usr/bin/env bash
# The whole test suite, as CI runs it on a fresh machine (see README "Set-up").
# Installs what it needs (the chart font, Slurm, a bare-metal Rust target for the no_std
# proof), then: format, lints, tests (f32 and f64 builds), a sweep's job array on a real
# one-node Slurm, docs, the no_std build with and without
# defmt, a dependency-graph check that nothing turns std on in the kernel, and that the
# benches build.
set -euo pipefail
cd "$(dirname "$0")"

step() { printf '\n== %s\n' "$*"; }

step "chart font (sionne report: DejaVu Sans, Debian fonts-dejavu-core)"
font=/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf
if [ ! -f "$font" ]; then
    (apt-get update -qq && apt-get install -y -qq fonts-dejavu-core) || true
fi
if [ ! -f "$font" ]; then
    # Without it the report tests fail with a one-line message naming the package.
    echo "WARNING: $font could not be installed (apt-get install -y fonts-dejavu-core)" >&2
fi

step "format"
cargo fmt --all -- --check

step "lints (clippy pedantic, reasoned allow-list in Cargo.toml)"
cargo clippy --workspace --all-targets -- -D warnings

step "tests (default f32 build, the ci profile: release optimisation, no LTO)"
cargo test --workspace --profile ci

step "Slurm: a sweep's job array on a one-node Slurm on localhost (tests/slurm-local.sh)"
# Installs slurm-wlm and starts the daemons when none answers; about 35 s here. Exit 77
# means no Slurm could be brought up on this machine: say so loudly, as for the target
# below, rather than fail the suite on the machine. Any other failure fails the suite.
slurm_rc=0
PROFILE=ci tests/slurm-local.sh --install || slurm_rc=$?
if [ "$slurm_rc" -eq 77 ]; then
    echo "WARNING: no Slurm could be brought up here; the job array was NOT checked against Slurm" >&2
elif [ "$slurm_rc" -ne 0 ]; then
    exit "$slurm_rc"
fi

step "viewer compatibility: recordings as Foxglove/Lichtblick open them (tests/viewer/run.sh)"
PROFILE=ci tests/viewer/run.sh
step "Python clients against a live run and a recording (examples/python/run.sh)"
PROFILE=ci examples/python/run.sh

step "tests (f64 build)"
cargo test --profile ci -p sionne-tests --features sionne-host/f64

step "docs"
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps -p sionne-kernel -p sionne-host

step "no_std: the kernel for a bare-metal target"
target=thumbv7em-none-eabihf
if ! rustup target list --installed 2>/dev/null | grep -qx "$target"; then
    rustup target add "$target" || true
fi
if rustup target list --installed 2>/dev/null | grep -qx "$target"; then
    cargo build -p sionne-kernel --target "$target"
    cargo build -p sionne-kernel --target "$target" --features defmt
    cargo build -p sionne-kernel --target "$target" --features f64
else
    # The target is downloaded by rustup; if this machine cannot reach it, say so loudly
    # rather than fail the suite on the network (the dependency check below still runs).
    echo "WARNING: $target could not be installed; the bare-metal build was NOT checked" >&2
fi

step "no_std: no std feature anywhere in the kernel's dependency graph"
graph=$(cargo tree -p sionne-kernel --target "$target" -e features,normal,no-proc-macro --features defmt)
if grep -E 'feature "std"|feature "alloc"' <<<"$graph"; then
    echo "the kernel's dependency graph enables std or alloc (above)" >&2
    exit 1
fi
echo "ok: $(grep -c . <<<"$graph") lines, no std/alloc feature"

step "benches build"
cargo bench --profile ci -p sionne-benches --no-run

echo
echo "ci.sh: all checks passed"
