#!/usr/bin/env bash
# Viewer compatibility (issue 21): records two short runs with the `sionne` binary and
# checks them, and the shipped recordings/mini-plug.mcap, the way Foxglove and Lichtblick
# open a file (check.mjs: playback range from the chunk indexes, parseJsonSchema on every
# schema, the official @foxglove/schemas). Installs its npm packages into this folder
# (npm ci, from package-lock.json). PROFILE selects the cargo profile (default ci).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
profile="${PROFILE:-ci}"

command -v node >/dev/null || { echo "tests/viewer: node is not installed (Node 18 or later)" >&2; exit 1; }
(cd "$here" && npm ci --no-audit --no-fund --loglevel=error)
(cd "$root" && cargo build --quiet --profile "$profile" -p sionne-host)
bin="$root/target/$profile/sionne"

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
# 300 steps are 0.017 s of flow: the scene's window opens at the flow's start so that it
# holds samples (the preset's opens at 0.1 s, and an empty window is refused).
printf 'base = "mini-plug"\n[sensors]\nstart = 0.0\n' >"$tmp/mini-plug.toml"
"$bin" run "$tmp/mini-plug.toml" --steps 300 --sample-every 30 --particles-every 150 --threads 2 \
    --record "$tmp/mini-plug.mcap" --quiet
"$bin" run bed-small --steps 400 --sample-every 20 --particles-every 100 \
    --record "$tmp/bed-small.mcap" --quiet
node "$here/check.mjs" "$tmp/mini-plug.mcap" "$tmp/bed-small.mcap" "$root/recordings/mini-plug.mcap"
