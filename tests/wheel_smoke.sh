#!/usr/bin/env bash
# Install a built wheel into a fresh virtual environment of every CPython 3.10-3.13 on this machine
# and run a smoke test in each (outside the source tree, so the installed package is the one tested).
#
#     bash tests/wheel_smoke.sh                  # builds the wheel first (maturin, abi3, manylinux_2_17 via zig)
#     bash tests/wheel_smoke.sh dist/passwmr-*.whl
#
# Building: `pip install maturin ziglang`, then
#     maturin build --release --zig --compatibility manylinux_2_17 --out dist
# (without zig, the host's glibc decides the tag: `--compatibility manylinux_2_35` on glibc 2.36).
set -euo pipefail
cd "$(dirname "$0")/.."
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if [[ $# -ge 1 ]]; then
    wheel=$(realpath "$1")
else
    CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$PWD/target} nice maturin build --release --zig \
        --compatibility manylinux_2_17 --out "$work/dist" >&2
    wheel=$(ls "$work"/dist/passwmr-*.whl)
fi
echo "wheel: $(basename "$wheel")"
[[ $(basename "$wheel") == *-cp310-abi3-*manylinux* ]] || { echo "not an abi3 manylinux wheel"; exit 1; }

pythons=()
for v in 3.10 3.11 3.12 3.13; do
    for exe in /root/.pyenv/versions/$v*/bin/python$v "$(command -v python$v || true)"; do
        if [[ -x $exe ]]; then pythons+=("$exe"); break; fi
    done
done
[[ ${#pythons[@]} -gt 0 ]] || { echo "no CPython 3.10-3.13 found"; exit 1; }

status=0
for py in "${pythons[@]}"; do
    version=$("$py" -c 'import sys; print("%d.%d.%d" % sys.version_info[:3])')
    env="$work/venv-$version"
    "$py" -m venv "$env"
    start=$SECONDS
    if ! "$env/bin/pip" install -q --disable-pip-version-check "$wheel" >"$work/pip-$version.log" 2>&1; then
        echo "Python $version: FAILED to install"; tail -5 "$work/pip-$version.log"; status=1; continue
    fi
    if (cd "$work" && "$env/bin/python" - <<'PY'
import math, subprocess, sys, tempfile
from pathlib import Path

import passwmr

assert Path(passwmr.__file__).is_relative_to(sys.prefix), passwmr.__file__  # the installed copy
r = passwmr.presets.get("fig4").run()
s = r.summary.iloc[0]
assert s["n_switch"] == 36 and abs(s["t_enter"] - 17.6) < 0.1, (s["n_switch"], s["t_enter"])
assert passwmr.presets.get("fig6").run(t_end=1.0).summary["status"].tolist() == ["ok"]
assert passwmr.cm_bound(1.0, 0.0, math.pi / 2, 0.1, 0.01) > 0
out = Path(tempfile.mkdtemp()) / "s"
spec = {"sweep": {"samples": 8, "t_end": 2.0, "dt": 2e-3, "supervisor": ["theorem", "dwell"]},
        "params": {"b": {"dist": "uniform", "low": 1, "high": 4}},
        "initial": {"radius": 1.0, "bearing": {"dist": "uniform", "low": "-pi", "high": "pi"}, "theta0": 0.0}}
data = passwmr.sweep.run(spec, out, progress=False)
assert data.complete and len(data.robots) == 16
exe = Path(sys.executable).parent / "passwmr"
version = subprocess.run([exe, "--version"], capture_output=True, text=True, check=True).stdout.strip()
assert version == f"passwmr {passwmr.__version__}", version
print(f"fig4 36 switches, a 16-robot sweep, {version}")
PY
    ) >"$work/smoke-$version.log" 2>&1; then
        echo "Python $version: ok ($(tail -1 "$work/smoke-$version.log"); $((SECONDS - start)) s with the install)"
    else
        echo "Python $version: FAILED"; tail -15 "$work/smoke-$version.log"; status=1
    fi
done
exit $status
