#!/usr/bin/env bash
# Install the Python tools that check our MCAP recordings independently of the Rust code
# (scripts/check_mcap.py) into the project-local, git-ignored venv .pytools/.
#
# Pinned from PyPI: mcap (the reference Python reader), jsonschema (validates every JSON
# message against its channel's JSON Schema), mcap's decompressors zstandard and lz4, and
# pandas (tests/report/python.rs reads a study's results.csv and results.jsonl with it, as a
# user would; numpy comes with it).
# Idempotent: a venv that already holds exactly these versions is left alone; otherwise the
# venv is (re)created and the pins installed. Needs python3 with venv and PyPI reachable.
#
# Usage: scripts/install_pytools.sh            (from anywhere)
#        .pytools/bin/python scripts/check_mcap.py FILE
set -euo pipefail

PINS=(
    "mcap==1.6.0"
    "jsonschema==4.26.0"
    "zstandard==0.25.0"
    "lz4==4.4.5"
    "pandas==3.1.2"
)

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
VENV="$ROOT/.pytools"
PY="$VENV/bin/python"

die() { echo "install_pytools: error: $*" >&2; exit 1; }

# True when the venv's python imports the tools at exactly the pinned versions.
have_pins() {
    [[ -x "$PY" ]] || return 1
    "$PY" - "${PINS[@]}" <<'PYEOF' >/dev/null 2>&1
import sys
from importlib.metadata import version
for pin in sys.argv[1:]:
    name, want = pin.split("==")
    if version(name) != want:
        sys.exit(1)
import mcap.reader, jsonschema, zstandard, lz4.frame, pandas  # noqa: F401  (importable, not only listed)
PYEOF
}

if have_pins; then
    echo "install_pytools: ${PINS[*]} already installed in $VENV"
    exit 0
fi

command -v python3 >/dev/null || die "python3 is needed (apt-get install python3 python3-venv)"
python3 -c 'import venv, ensurepip' 2>/dev/null \
    || die "python3's venv/ensurepip modules are missing (apt-get install python3-venv)"

if [[ ! -x "$PY" ]]; then
    echo "install_pytools: creating venv $VENV"
    rm -rf "$VENV"
    python3 -m venv "$VENV" || die "python3 -m venv $VENV failed"
fi
echo "install_pytools: installing ${PINS[*]} from PyPI ..."
if ! "$PY" -m pip install --quiet --disable-pip-version-check "${PINS[@]}"; then
    die "pip could not install ${PINS[*]}. Is PyPI reachable (pip config list)?"
fi
have_pins || die "installed, but $PY cannot import the pinned versions of ${PINS[*]}"
echo "install_pytools: done; run .pytools/bin/python scripts/check_mcap.py FILE"
