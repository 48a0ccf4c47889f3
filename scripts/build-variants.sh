#!/usr/bin/env bash
# Build the other arithmetic of the binary for sweeps that compare builds (`build = "f64"`
# or `"f32-approx"` in a sweep file): each goes into its own target folder and is copied
# beside the default release binary as target/release/sionne-<build>.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p sionne-host
for variant in "f64:f64" "f32-approx:approx-math"; do
    name=${variant%%:*}
    feature=${variant#*:}
    cargo build --release -p sionne-host --features "$feature" --target-dir "target/$name"
    cp "target/$name/release/sionne" "target/release/sionne-$name"
    echo "target/release/sionne-$name"
done
