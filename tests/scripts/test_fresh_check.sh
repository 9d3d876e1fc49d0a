#!/usr/bin/env bash
# scripts/fresh-check.sh under bad conditions, each in a private mount namespace with no network:
# a full disk, and a stale mount of an earlier run followed by a bootstrap that cannot download
# (or, where debootstrap is absent, an install of it that cannot download). Each must stop with a
# message that names the cause, never a bare shell error, and leave no mount behind.
# usage: test_fresh_check.sh SOURCE_DIR      (exit 77: skipped, with the reason)
set -uo pipefail
src=$1
skip() { echo "skipped (fresh-check under bad conditions): $*"; exit 77; }
[ "$(id -u)" -eq 0 ] || skip "needs root (mount namespaces)"
git -C "$src" rev-parse HEAD >/dev/null 2>&1 || skip "$src is not a git checkout"
unshare --mount --net --propagation private true 2>/dev/null || skip "unshare --mount --net is not permitted here"

fails=0
check() {  # check NAME OUTPUT EXIT_CODE PATTERN...
  local name=$1 out=$2 rc=$3; shift 3
  if ((rc == 0)); then echo "FAIL $name: exit code 0"; echo "$out"; fails=1; return; fi
  for p in "$@"; do
    grep -qE -- "$p" <<<"$out" || { echo "FAIL $name: no line matching '$p' in:"; echo "$out"; fails=1; return; }
  done
  if grep -qE 'unbound variable|command not found|syntax error|line [0-9]+:' <<<"$out"; then
    echo "FAIL $name: a shell error reached the user:"; echo "$out"; fails=1; return
  fi
  echo "ok   $name (exit $rc):"; sed 's/^/       /' <<<"$out"
}

tmp=$(mktemp -d)
trap 'rm -rf --one-file-system "$tmp"' EXIT
chmod 755 "$tmp"

# 1. A full disk: the work folder is a 64 MiB tmpfs.
out=$(unshare --mount --net --propagation private bash -c '
  mkdir -p "$1/small" && mount -t tmpfs -o size=64m tmpfs "$1/small" &&
  bash "$2/scripts/fresh-check.sh" --workdir "$1/small/work" --cache "$1/small/cache"' _ "$tmp" "$src" 2>&1)
check full-disk "$out" $? 'only [0-9]+ MiB free in .*small/work' 'needs about [0-9]+ GiB'

# 2. A stale mount under the work folder, then no network at all.
out=$(unshare --mount --net --propagation private bash -c '
  mkdir -p "$1/work/root.old/proc" && mount -t tmpfs tmpfs "$1/work/root.old/proc" &&
  bash "$2/scripts/fresh-check.sh" --workdir "$1/work" --cache "$1/cache"
  rc=$?
  awk -v p="$1/" "index(\$5, p) == 1 { print \"left mounted: \" \$5 }" /proc/self/mountinfo
  exit $rc' _ "$tmp" "$src" 2>&1)
rc=$?
if command -v debootstrap >/dev/null; then
  cause='debootstrap could not download Debian 12 .* no network, or the mirror is unreachable'
else
  cause='debootstrap is not installed and apt-get could not install'
fi
check stale-mount-no-network "$out" $rc 'found mounts left under .*/work' 'unmounted them' 'removing .*root\.old' "$cause"
if grep -q 'left mounted' <<<"$out"; then echo "FAIL: mounts left behind"; fails=1; fi
# only the failed run's logs stay (root.*.logs); no root, no pid file
left=$(ls -A "$tmp/work" | grep -v '\.logs$')
[ -z "$left" ] || { echo "FAIL: left in $tmp/work: $left"; fails=1; }
exit "$fails"
