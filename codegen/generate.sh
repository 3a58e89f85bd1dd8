#!/usr/bin/env bash
# Generate one robot crate: codegen/generate.sh SPEC.yaml OUT_DIR
# Validates and derives the spec (Python, CasADi), writes its IR to a temporary
# file and emits OUT_DIR/<name>/ plus the registry OUT_DIR/all-robots/.
# A spec that fails validation changes nothing.
set -euo pipefail
if [ $# -ne 2 ]; then echo "usage: $0 SPEC.yaml OUT_DIR" >&2; exit 2; fi
if [ ! -f "$1" ]; then echo "$1: no such spec file" >&2; exit 2; fi
spec=$(realpath "$1")
out=$(realpath -m "$2")
repo=$(cd "$(dirname "$0")/.." && pwd)
ir=$(mktemp "${TMPDIR:-/tmp}/flexdae-ir.XXXXXX.json")
trap 'rm -f "$ir"' EXIT
(cd "$repo/codegen" && "$repo/.venv/bin/python" -m flexdae_codegen "$spec" --ir "$ir")
cargo run --quiet --release --manifest-path "$repo/Cargo.toml" -p flexdae-emit -- "$ir" --out "$out"
