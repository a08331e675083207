#!/usr/bin/env bash
# Unpack the C headers of a CPython release for cross builds of the native module.
#
#     tools/cross/cpython_headers.sh DEST VERSION SUITE
#
# DEST/Include is the source's Include/ (the headers every platform shares) and DEST/PC/pyconfig.h
# the Windows configuration header (3.13's PC/pyconfig.h.in with its one substitution left
# undefined: the default, GIL build). The upstream source is the `.orig.tar.*` of Debian's
# `pythonVERSION` source package of SUITE (bookworm ships 3.11, trixie 3.13), fetched with
# apt-get from the machine's configured Debian mirror (tools/debian_mirror.sh) through a source
# list of its own under DEST, so the system's apt sources and installed packages are never
# changed. Nothing is done when DEST/Include/Python.h is already there.
set -euo pipefail

dest=${1:?usage: tools/cross/cpython_headers.sh DEST VERSION SUITE}
version=${2:?usage: tools/cross/cpython_headers.sh DEST VERSION SUITE}
suite=${3:?usage: tools/cross/cpython_headers.sh DEST VERSION SUITE}

if [ -f "$dest/Include/Python.h" ] && [ -f "$dest/PC/pyconfig.h" ]; then exit 0; fi

work="$dest.download"
rm -rf "$work"
mkdir -p "$work/lists/partial"
cat >"$work/sources.list" <<LIST
deb-src [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] $("$(dirname "$0")/../debian_mirror.sh") $suite main
LIST
apt_opts=(-o "Dir::Etc::SourceList=$work/sources.list" -o "Dir::Etc::SourceParts=/dev/null"
  -o "Dir::State::Lists=$work/lists")
apt-get "${apt_opts[@]}" update -qq
(cd "$work" && apt-get "${apt_opts[@]}" source --download-only "python$version" >/dev/null)
orig=$(ls "$work"/python"$version"_*.orig.tar.* | head -n 1)  # .xz or .gz: tar reads both
top=$(tar -tf "$orig" | sed -n '1s|/.*||p')  # sed reads the whole list: no SIGPIPE
tar -xf "$orig" -C "$work" "$top/Include" "$top/PC"
rm -rf "$dest"
mkdir -p "$dest/PC"
mv "$work/$top/Include" "$dest/Include"
if [ -f "$work/$top/PC/pyconfig.h" ]; then
  cp "$work/$top/PC/pyconfig.h" "$dest/PC/pyconfig.h"
else
  sed 's|^#undef Py_GIL_DISABLED$|/* #undef Py_GIL_DISABLED */|; s|@[A-Z_]*@||' \
    "$work/$top/PC/pyconfig.h.in" >"$dest/PC/pyconfig.h"
fi
basename "$orig" >"$dest/SOURCE"
rm -rf "$work"
echo "CPython $version headers from $(cat "$dest/SOURCE") in $dest" >&2
