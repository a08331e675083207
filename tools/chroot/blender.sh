#!/usr/bin/env bash
# Debian's Blender of a root (tools/chroot/make_root.sh) as a command of the host, for tests
# that start Blender as a program (tests/farm: the tasks of `openjd run`, the Flamenco commands):
#
#     ORIENTKIT_CHROOT=ROOT tools/chroot/blender.sh ARGS...          (run as root)
#
# Runs `blender ARGS...` through tools/chroot/run.sh on this checkout (read-only at /src) and
# its build/ (writable at /src/build); its exit status is Blender's. An argument naming a path
# in the checkout is given the root's name for it (/src/...); paths under /tmp are the same on
# both sides (run.sh binds the host's /tmp), so the files a test shares with the host live
# there. The caller's BLENDER_USER_* variables are passed on (run.sh passes nothing else).
set -euo pipefail

root=${ORIENTKIT_CHROOT:?ORIENTKIT_CHROOT names the root (tools/chroot/make_root.sh)}
checkout=$(cd "$(dirname "$0")/../.." && pwd)
args=()
for arg in "$@"; do
  case $arg in
    "$checkout"/*) args+=("/src/${arg#"$checkout"/}") ;;
    *) args+=("$arg") ;;
  esac
done
user_env=()
for name in BLENDER_USER_RESOURCES BLENDER_USER_CONFIG BLENDER_USER_SCRIPTS \
  BLENDER_USER_DATAFILES BLENDER_USER_EXTENSIONS; do
  [ -z "${!name:-}" ] || user_env+=("$name=${!name}")
done
exec "$checkout/tools/chroot/run.sh" "$root" "$checkout" "$checkout/build" \
  env "${user_env[@]}" blender "${args[@]}"
