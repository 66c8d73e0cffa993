#!/usr/bin/env bash
# Set up and start the operator console with the shipped default model.
# Usage: bash scripts/run.sh [smi-console serve options...]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/smi-console serve "$@"
