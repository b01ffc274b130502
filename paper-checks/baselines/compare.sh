#!/usr/bin/env bash
# Side-by-side timings: Rust (examples/bench_baseline.rs, release) vs Python (baseline.py:
# CVXPY+Clarabel for the KYP LMI, numpy batched SVD for the Theorem 1/2 bounds), on the same
# seeded instances, in one run. Prints both JSON lines and the ratios.
#   paper-checks/baselines/compare.sh            # REPEATS=21 by default
#   REPEATS=51 paper-checks/baselines/compare.sh
set -euo pipefail
HERE="$(cd "$(dirname "$0")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
REPEATS="${REPEATS:-21}"
PY="${PYTHON:-python3}"

if ! "$PY" -c 'import numpy, cvxpy, clarabel' >/dev/null 2>&1; then
    echo "compare.sh: Python packages missing (need numpy, cvxpy, clarabel): pip install cvxpy clarabel numpy" >&2
    echo "compare.sh: skipping the baseline comparison." >&2
    exit 0
fi

cd "$ROOT"
cargo build --release --example bench_baseline >&2
BIN="${CARGO_TARGET_DIR:-$ROOT/target}/release/examples/bench_baseline"
# Export the instances, then time Rust and Python back to back.
RUST_JSON="$("$BIN" --export "$HERE" --repeats "$REPEATS")"
PY_JSON="$(BASELINE_REPEATS="$REPEATS" "$PY" "$HERE/baseline.py")"
echo "rust:   $RUST_JSON"
echo "python: $PY_JSON"
RUST_JSON="$RUST_JSON" PY_JSON="$PY_JSON" "$PY" - <<'PYEOF'
import json, os
r = json.loads(os.environ["RUST_JSON"]); p = json.loads(os.environ["PY_JSON"])
kyp = p["kyp_cvxpy_clarabel_ms"] / r["kyp_verify_ms"]
bnd = p["theorems_1_2_numpy_ms"] / r["theorems_1_2_ms"]
print(json.dumps({
    "kyp_speedup_vs_cvxpy_clarabel": kyp, "kyp_target": 10, "kyp_meets_target": kyp >= 10,
    "bounds_speedup_vs_numpy": bnd, "bounds_target": 5, "bounds_meets_target": bnd >= 5,
    "max_rel_diff_vs_rust": p["max_rel_diff_vs_rust"],
}, indent=2))
PYEOF
