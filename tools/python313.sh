#!/usr/bin/env bash
# Print the path of a CPython 3.13 interpreter, building one first if none is found.
#
#     tools/python313.sh CACHE_DIR [PYTHON313]
#
# 1. PYTHON313, if given, must run (an error otherwise: an explicit choice is never replaced).
# 2. Else `python3.13` on PATH, if it runs.
# 3. Else CACHE_DIR/python-3.13/bin/python3.13, built here once from the upstream source that
#    Debian 13 (trixie) ships in its `python3.13` source package (the `.orig.tar.xz`): the source
#    is fetched with apt-get from the machine's configured Debian mirror (tools/debian_mirror.sh)
#    through a source list of its own under
#    CACHE_DIR, so the system's apt sources and installed packages are never changed (no Debian 13
#    binary is installed). Configured with --enable-shared and without PGO (about 6 minutes on
#    2 cores); the Debian 12 -dev packages it compiles against are installed with apt-get.
#
# Everything but the interpreter's path goes to stderr, so `$(tools/python313.sh DIR)` is the path.
set -euo pipefail

cache=${1:?usage: tools/python313.sh CACHE_DIR [PYTHON313]}
explicit=${2:-}

runs() { "$1" -c 'import sys, ssl, zlib, ctypes; assert sys.version_info[:2] == (3, 13)' 2>/dev/null; }

if [ -n "$explicit" ]; then
  runs "$explicit" || { echo "PYTHON313=$explicit is not a working CPython 3.13" >&2; exit 1; }
  echo "$explicit"
  exit 0
fi
if found=$(command -v python3.13 2>/dev/null) && runs "$found"; then
  echo "$found"
  exit 0
fi

prefix="$cache/python-3.13"
if runs "$prefix/bin/python3.13"; then
  echo "$prefix/bin/python3.13"
  exit 0
fi
# One build at a time per cache (two make runs sharing it would remove each other's sources); a
# run that waited takes the interpreter the other one built.
mkdir -p "$cache"
exec 9>"$cache/python-3.13.lock"
flock 9
if runs "$prefix/bin/python3.13"; then
  echo "$prefix/bin/python3.13"
  exit 0
fi

echo "no CPython 3.13 found: building one into $prefix (about 6 minutes)" >&2
# The -dev packages of the standard library's C modules pip and Blender's bpy import (ssl, zlib,
# ctypes, bz2, lzma, sqlite3, readline, uuid); Debian 12 versions, from the system's own sources.
deps="build-essential xz-utils libssl-dev zlib1g-dev libbz2-dev liblzma-dev libffi-dev \
  libsqlite3-dev libreadline-dev libncurses-dev uuid-dev libgdbm-dev libexpat1-dev"
missing=""
for p in $deps; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
if [ -n "$missing" ]; then
  echo "installing Debian packages:$missing" >&2
  apt-get update -qq >&2 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $missing >&2
fi

work="$cache/python-3.13-src"
rm -rf "$work"
mkdir -p "$work/lists/partial"
# A source list of trixie's sources only, read by these apt-get calls alone.
mirror=$("$(dirname "$0")/debian_mirror.sh")
cat >"$work/trixie.list" <<EOF
deb-src [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] $mirror trixie main
EOF
apt_opts=(-o "Dir::Etc::SourceList=$work/trixie.list" -o "Dir::Etc::SourceParts=/dev/null"
  -o "Dir::State::Lists=$work/lists")
apt-get "${apt_opts[@]}" update -qq >&2
(cd "$work" && apt-get "${apt_opts[@]}" source --download-only python3.13 >&2)

orig=$(ls "$work"/python3.13_*.orig.tar.xz | head -n 1)
mkdir -p "$work/src"
tar -xJf "$orig" -C "$work/src" --strip-components=1
cd "$work/src"
./configure --prefix="$prefix" --enable-shared LDFLAGS="-Wl,-rpath,$prefix/lib" >"$work/configure.log" 2>&1 ||
  { tail -n 40 "$work/configure.log" >&2; exit 1; }
make -j "$(nproc)" >"$work/make.log" 2>&1 || { tail -n 40 "$work/make.log" >&2; exit 1; }
make install >"$work/install.log" 2>&1 || { tail -n 40 "$work/install.log" >&2; exit 1; }
cd "$cache"
rm -rf "$work"
runs "$prefix/bin/python3.13" || { echo "the built $prefix/bin/python3.13 does not run" >&2; exit 1; }
echo "built $("$prefix/bin/python3.13" --version) in $prefix" >&2
echo "$prefix/bin/python3.13"
