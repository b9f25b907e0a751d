#!/usr/bin/env bash
# Install the MuJoCo library that hil-sim's `mujoco` feature links against,
# and print the environment the build and the tests need.
#
#   eval "$(scripts/mujoco-env.sh)"
#   cargo test -p hil-sim --features mujoco
#
# The library comes from the PyPI wheel `mujoco==MUJOCO_VERSION` (it ships
# libmujoco.so and its headers); it is unpacked into .mujoco/ at the
# repository root (ignored by git). mujoco-rs is built for exactly one
# MuJoCo version: MUJOCO_VERSION must be the one in its version's
# `+mj-X.Y.Z` suffix (hil-sim/Cargo.toml).
set -euo pipefail
MUJOCO_VERSION=3.17.0
root="$(cd "$(dirname "$0")/.." && pwd)"
dest="$root/.mujoco/$MUJOCO_VERSION"
lib="$dest/lib"

if [ ! -f "$lib/libmujoco.so.$MUJOCO_VERSION" ]; then
  command -v python3 >/dev/null || { echo "mujoco-env: python3 (with pip) is needed to fetch the wheel" >&2; exit 1; }
  tmp="$(mktemp -d)"
  trap 'rm -rf "$tmp"' EXIT
  echo "mujoco-env: downloading the mujoco==$MUJOCO_VERSION wheel from PyPI" >&2
  # Any CPython wheel of this version carries the same C library; asking
  # for one platform and Python makes the download independent of the
  # local Python.
  python3 -m pip download --quiet --no-deps --only-binary=:all: \
    --platform manylinux_2_28_x86_64 --python-version 3.11 --implementation cp \
    --dest "$tmp" "mujoco==$MUJOCO_VERSION" >&2
  wheel="$(ls "$tmp"/mujoco-"$MUJOCO_VERSION"-*.whl)"
  mkdir -p "$lib" "$dest/include"
  python3 - "$wheel" "$dest" "$MUJOCO_VERSION" <<'PY'
import sys, zipfile, pathlib
wheel, dest, version = sys.argv[1], pathlib.Path(sys.argv[2]), sys.argv[3]
with zipfile.ZipFile(wheel) as z:
    for name in z.namelist():
        if name == f"mujoco/libmujoco.so.{version}":
            (dest / "lib" / f"libmujoco.so.{version}").write_bytes(z.read(name))
        elif name.startswith("mujoco/include/") and not name.endswith("/"):
            out = dest / "include" / name[len("mujoco/include/"):]
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_bytes(z.read(name))
PY
  [ -f "$lib/libmujoco.so.$MUJOCO_VERSION" ] || { echo "mujoco-env: the wheel holds no libmujoco.so.$MUJOCO_VERSION" >&2; exit 1; }
  echo "mujoco-env: installed into $dest" >&2
fi
# The linker looks for libmujoco.so; the wheel names it by version.
ln -sf "libmujoco.so.$MUJOCO_VERSION" "$lib/libmujoco.so"

echo "export MUJOCO_DYNAMIC_LINK_DIR=\"$lib\""
echo "export LD_LIBRARY_PATH=\"$lib\${LD_LIBRARY_PATH:+:\$LD_LIBRARY_PATH}\""
