#!/usr/bin/env bash
# The Python clients against the real thing: subscribe.py against a live
# `sionne run --publish` (every stream, particle frames included, checked below), and
# read_mcap.py --check against that run's recording and recordings/mini-plug.mcap. Makes a
# venv from PyPI (iceoryx2==0.10.*, mcap, jsonschema) in target/py-venv (VENV overrides).
# PROFILE selects the cargo profile (default ci).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
profile="${PROFILE:-ci}"
venv="${VENV:-$root/target/py-venv}"

if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet --disable-pip-version-check "iceoryx2==0.10.*" mcap jsonschema
py="$venv/bin/python"
(cd "$root" && cargo build --quiet --profile "$profile" -p sionne-host)
bin="$root/target/$profile/sionne"

tmp="$(mktemp -d)"
sub_pid=""
cleanup() {
    if [ -n "$sub_pid" ]; then kill "$sub_pid" 2>/dev/null || true; fi
    rm -rf "$tmp"
}
trap cleanup EXIT
prefix="sionne-py-$$"

# The subscriber first (it waits for a publisher), then the run.
"$py" "$here/subscribe.py" --service-prefix "$prefix" --count 5 --frames --json --seconds 120 \
    >"$tmp/live.jsonl" 2>"$tmp/sub.err" &
sub_pid=$!
for _ in $(seq 1 300); do
    grep -q "subscribed" "$tmp/sub.err" 2>/dev/null && break
    sleep 0.1
done
"$bin" run bed-small --steps 400 --sample-every 20 --particles-every 100 --quiet \
    --publish --service-prefix "$prefix" --record "$tmp/live.mcap"
wait "$sub_pid" || { cat "$tmp/sub.err" >&2; echo "examples/python: subscribe.py failed" >&2; exit 1; }
sub_pid=""

"$py" - "$tmp/live.jsonl" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
by = {k: [r for r in rows if r["stream"] == k] for k in ("pressure", "velocity", "status", "particles")}
for k in ("pressure", "velocity", "status"):
    steps = [r["step"] for r in by[k]]
    assert len(steps) >= 5, f"{k}: {len(steps)} samples"
    assert steps == sorted(steps) and all(s % 20 == 0 for s in steps), f"{k}: steps {steps}"
for r in by["pressure"]:
    assert r["count"] == len(r["cells"]) > 0, r
n = by["status"][-1]["particles"]
assert by["particles"], "no particle frame"
for f in by["particles"]:
    assert f["step"] % 100 == 0, f
    assert f["count"] == n, f"frame of {f['count']} particles, status says {n}"
    assert (f["first_id"], f["last_id"]) == (0, n - 1), f
print(f"subscribe.py: {', '.join(f'{len(v)} {k}' for k, v in by.items())}; frames of {n} particles")
PY
"$py" "$here/read_mcap.py" --check "$tmp/live.mcap" >/dev/null
"$py" "$here/read_mcap.py" --check "$root/recordings/mini-plug.mcap" >/dev/null
echo "read_mcap.py: the live run's recording and recordings/mini-plug.mcap check out"
