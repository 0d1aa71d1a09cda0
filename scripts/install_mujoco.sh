#!/usr/bin/env bash
# Install MuJoCo 3.17.0's shared library into the project-local, git-ignored .mujoco/lib/.
#
# mujoco-rs 7.0.0 binds MuJoCo 3.17.0 (Debian's libmujoco 2.2.2 is too old). The official
# PyPI wheel mujoco==3.17.0 ships mujoco/libmujoco.so.3.17.0; we download that wheel (no
# dependencies), verify its sha256, and extract that one file. Idempotent: a verified library
# already in place is left alone. .cargo/config.toml points MUJOCO_DYNAMIC_LINK_DIR here and
# build.rs adds an rpath, so binaries run without LD_LIBRARY_PATH.
#
# Usage: scripts/install_mujoco.sh            (from anywhere)
set -euo pipefail

VERSION=3.17.0
WHEEL="mujoco-${VERSION}-cp311-cp311-manylinux_2_27_x86_64.manylinux_2_28_x86_64.whl"
WHEEL_SHA256=d66928d86a2d1b601bbaa4dc11db50214d17d5301bb8afd84721313b67ff0874
LIB_SHA256=23496b023ee80fb61ab71167e94bc649f9941710fde96b18bb8204fb332523ad

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
LIB_DIR="$ROOT/.mujoco/lib"
LIB="$LIB_DIR/libmujoco.so.$VERSION"

die() { echo "install_mujoco: error: $*" >&2; exit 1; }

if [[ "$(uname -s)-$(uname -m)" != "Linux-x86_64" ]]; then
    die "this script knows the Linux x86_64 wheel only (this is $(uname -s)-$(uname -m)). \
Download MuJoCo $VERSION for your platform and set MUJOCO_DYNAMIC_LINK_DIR to its lib/ folder."
fi

have_lib() {
    [[ -f "$LIB" ]] && [[ "$(sha256sum "$LIB" | cut -d' ' -f1)" == "$LIB_SHA256" ]]
}

link() {
    ln -sfn "libmujoco.so.$VERSION" "$LIB_DIR/libmujoco.so"
}

if have_lib; then
    link
    echo "install_mujoco: MuJoCo $VERSION already installed in $LIB_DIR"
    exit 0
fi

command -v python3 >/dev/null || die "python3 is needed to run pip (apt-get install python3 python3-pip)"
python3 -m pip --version >/dev/null 2>&1 || die "pip is needed (apt-get install python3-pip)"
command -v sha256sum >/dev/null || die "sha256sum is needed (apt-get install coreutils)"
python3 -c 'import zipfile' || die "python3's zipfile module is missing"

mkdir -p "$ROOT/.mujoco/download" "$LIB_DIR"
DL="$ROOT/.mujoco/download"
if [[ ! -f "$DL/$WHEEL" ]] || [[ "$(sha256sum "$DL/$WHEEL" | cut -d' ' -f1)" != "$WHEEL_SHA256" ]]; then
    rm -f "$DL/$WHEEL"
    echo "install_mujoco: downloading $WHEEL from PyPI ..."
    if ! python3 -m pip download --quiet --no-deps --only-binary=:all: \
            --platform manylinux_2_28_x86_64 --python-version 3.11 --implementation cp \
            "mujoco==$VERSION" -d "$DL"; then
        die "pip could not download mujoco==$VERSION from PyPI. Is PyPI reachable (pip config list)?"
    fi
fi
[[ -f "$DL/$WHEEL" ]] || die "pip did not produce $WHEEL in $DL (got: $(ls "$DL"))"
GOT="$(sha256sum "$DL/$WHEEL" | cut -d' ' -f1)"
if [[ "$GOT" != "$WHEEL_SHA256" ]]; then
    rm -f "$DL/$WHEEL"
    die "sha256 mismatch for $WHEEL: expected $WHEEL_SHA256, got $GOT (file removed; run again)"
fi

python3 - "$DL/$WHEEL" "$LIB.tmp" <<PY
import sys, zipfile, shutil
wheel, out = sys.argv[1], sys.argv[2]
with zipfile.ZipFile(wheel) as z, z.open("mujoco/libmujoco.so.$VERSION") as src, open(out, "wb") as dst:
    shutil.copyfileobj(src, dst)
PY
mv "$LIB.tmp" "$LIB"
have_lib || die "extracted library does not match sha256 $LIB_SHA256"
link
echo "install_mujoco: installed MuJoCo $VERSION in $LIB_DIR"
