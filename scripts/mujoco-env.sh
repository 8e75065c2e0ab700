#!/usr/bin/env bash
# Prepares the MuJoCo C library for `cargo build --features mujoco` and prints the environment
# that build and its binaries need:
#
#   eval "$(scripts/mujoco-env.sh)"
#   cargo build --release --features mujoco
#
# The library comes from the `mujoco` wheel on PyPI (the version mujoco-rs binds), installed once
# into a virtual environment: target/mujoco-venv, or $GAGRASP_MUJOCO_VENV. The folder
# target/mujoco-lib then holds libmujoco.so (what mujoco-rs links against,
# MUJOCO_DYNAMIC_LINK_DIR) and its versioned name (what the binaries load, LD_LIBRARY_PATH).
# The same venv's Python (with the `mujoco` package) is printed as GAGRASP_MUJOCO_PYTHON, which
# the test that loads an exported scene in MuJoCo's Python package uses. Progress goes to stderr,
# only the `export` lines to stdout.
set -euo pipefail
version=3.17.0
root="$(cd "$(dirname "$0")/.." && pwd)"
venv="${GAGRASP_MUJOCO_VENV:-$root/target/mujoco-venv}"
libdir="$root/target/mujoco-lib"
python="$venv/bin/python"
if ! "$python" -c "import mujoco, sys; sys.exit(mujoco.__version__ != '$version')" 2>/dev/null; then
    echo "mujoco-env: installing mujoco==$version into $venv" >&2
    [ -x "$python" ] || python3 -m venv "$venv" >&2
    "$python" -m pip install --quiet --disable-pip-version-check "mujoco==$version" >&2
fi
package="$("$python" -c 'import mujoco, os; print(os.path.dirname(mujoco.__file__))')"
library="$package/libmujoco.so.$version"
if [ ! -f "$library" ]; then
    echo "mujoco-env: $library is missing from the wheel" >&2
    exit 1
fi
mkdir -p "$libdir"
ln -sf "$library" "$libdir/libmujoco.so.$version"
ln -sf "$library" "$libdir/libmujoco.so"
echo "export MUJOCO_DYNAMIC_LINK_DIR=\"$libdir\""
echo "export LD_LIBRARY_PATH=\"$libdir\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}\""
echo "export GAGRASP_MUJOCO_PYTHON=\"$python\""
