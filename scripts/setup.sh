#!/usr/bin/env bash
# Create .venv and install SMI Console into it (plus the dev tools with --dev).
# Usage: bash scripts/setup.sh [--dev] [--editable]
set -euo pipefail
cd "$(dirname "$0")/.."
dev=0; editable=0
for a in "$@"; do
  case "$a" in
    --dev) dev=1 ;;
    --editable) editable=1 ;;
    *) echo "setup.sh: unknown option $a (valid: --dev --editable)" >&2; exit 2 ;;
  esac
done
PY=${PYTHON:-python3}
"$PY" -c 'import sys; assert sys.version_info >= (3, 11), "Python >= 3.11 is required (MuJoCo wheels)"'
[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
# torch is pinned to the CPU build (the README explains why).
target="."
[ "$editable" = 1 ] && target="-e ."
# The page's chart library (uPlot, MIT) from the npm registry, before the package is built
# (the wheel carries web/ as it is). Without npm the page draws its charts itself.
if command -v npm >/dev/null 2>&1; then
  npm ci --prefix web --no-audit --no-fund --loglevel=error >/dev/null \
    || echo "setup.sh: npm ci failed in web/; the page falls back to its own charts" >&2
else
  echo "setup.sh: npm not found; the page falls back to its own charts (install Node.js for uPlot)" >&2
fi
.venv/bin/python -m pip install -q torch==2.13.0
.venv/bin/python -m pip install -q $target
if [ "$dev" = 1 ]; then
  .venv/bin/python -m pip install -q "pytest>=8" "ruff==0.17.8" "httpx>=0.27" "playwright>=1.45" "ray>=2.30,<3" "schemathesis>=4.3,<5"
  # The episodes' LeRobot export (pyarrow, pandas) and LeRobot's own loader for its test
  # (docs/episodes.md): what lerobot 0.4.4's dataset module imports, in lerobot's ranges;
  # lerobot itself without its pins (torch < 2.11 would replace ours) into a folder of its
  # own that the tests add to sys.path, so the venv's torch and `pip check` stay as they are.
  .venv/bin/python -m pip install -q "pyarrow>=15" "pandas>=2" "datasets>=4,<5" "huggingface-hub>=0.34.2,<0.36" "accelerate>=1.10,<2" "av>=15,<16"
  .venv/bin/python -m pip install -q --no-deps --upgrade --target .venv/lerobot "lerobot==0.4.4"
fi
echo "installed: $(.venv/bin/smi-console --version)"
