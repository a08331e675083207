#!/usr/bin/env bash
# Print the URI of the Debian archive this machine's apt is configured with: the first source
# of type `deb` for the system's own suite (bookworm on Debian 12), from one-line `.list` files
# and deb822 `.sources` files alike. tools/python313.sh and tools/cross/cpython_headers.sh fetch
# the sources of other suites from it, so a machine behind a mirror never asks for another host.
# Prints http://deb.debian.org/debian when nothing is configured.
#
#     tools/debian_mirror.sh [APT_DIR]     (default /etc/apt)
set -euo pipefail

codename=$(sed -n 's/^VERSION_CODENAME=//p' /etc/os-release)
apt=${1:-/etc/apt}
files=()
[ -f "$apt/sources.list" ] && files+=("$apt/sources.list")
for f in "$apt"/sources.list.d/*.list "$apt"/sources.list.d/*.sources; do
  [ -f "$f" ] && files+=("$f")
done

# The first match of one file, or nothing.
first_uri() {
  awk -v suite="$codename" '
    function stanza_end() {
      if (!found && types ~ /(^|[[:space:]])deb([[:space:]]|$)/ && suites ~ (" " suite " ")) {
        print uris; found = 1
      }
      types = ""; uris = ""; suites = ""
    }
    found { next }
    # One-line format: deb [options] URI SUITE COMPONENTS...
    /^[[:space:]]*deb[[:space:]]/ {
      sub(/\[[^]]*\][[:space:]]*/, "")
      if ($3 == suite) { print $2; found = 1 }
      next
    }
    # deb822 format: stanzas separated by blank lines.
    /^[[:space:]]*$/ { stanza_end(); next }
    /^Types:/  { types = substr($0, 7) }
    /^URIs:/   { uris = $2 }
    /^Suites:/ { suites = " " substr($0, 8) " " }
    END { stanza_end() }
  ' "$1"
}

uri=""
for f in "${files[@]}"; do
  uri=$(first_uri "$f")
  [ -n "$uri" ] && break
done
echo "${uri:-http://deb.debian.org/debian}"
