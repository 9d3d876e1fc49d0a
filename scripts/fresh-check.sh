#!/usr/bin/env bash
# Proves the README's commands on a fresh Debian 12 machine: bootstraps a minimal Debian 12 root
# (debootstrap --variant=minbase bookworm), clones the commit under test into it as CI lays it out
# (/work/main, with ../shared beside it), and runs a README command there in a chroot, so every
# package the project needs must come from its own set-up script, never from this host.
#
# usage: scripts/fresh-check.sh [--test | --demo | --docker]... [options]
#   --test     bash scripts/test.sh with RECOAT_WITH_PARAVIEW=1 (the default; what CI runs)
#   --demo     bash scripts/demo.sh, then checks quick-output/metrics.json
#   --docker   builds docker/Dockerfile with buildah (chroot isolation) on the bootstrapped root
#              imported as a local base image, runs recoat-server from the image and a job in it
#   --rev REV        commit to check (default HEAD; uncommitted changes are never included)
#   --workdir DIR    where roots are built (default /var/tmp/recoat-fresh; needs 5 GiB free)
#   --cache DIR      downloaded .deb files kept between runs (default /var/cache/recoat-fresh);
#                    only downloads are cached, every root is bootstrapped and installed anew
#   --mirror URL     Debian mirror (default $RECOAT_DEBIAN_MIRROR or http://deb.debian.org/debian)
#   --keep           keep the root afterwards (it is removed by default, also on failure)
#
# Needs root. Mounts (proc, sys, dev) live in a private mount and PID namespace of their own, so
# they vanish with the run on every exit path (failure, Ctrl-C, even kill -9) and every process
# started in the root ends with it. Exit code: that of the failed step, 0 when all passed.
set -euo pipefail

repo=$(cd "$(dirname "$0")/.." && pwd)
modes=() rev=HEAD keep=0
work=/var/tmp/recoat-fresh cache=/var/cache/recoat-fresh
mirror=${RECOAT_DEBIAN_MIRROR:-http://deb.debian.org/debian}
while (($#)); do
  case "$1" in
    --test | --demo | --docker) modes+=("${1#--}") ;;
    --rev) rev=${2:?--rev needs a commit}; shift ;;
    --workdir) work=${2:?--workdir needs a folder}; shift ;;
    --cache) cache=${2:?--cache needs a folder}; shift ;;
    --mirror) mirror=${2:?--mirror needs a URL}; shift ;;
    --keep) keep=1 ;;
    -h | --help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) echo "fresh-check: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
  shift
done
((${#modes[@]})) || modes=(test)

# Messages go to the script's own stdout and stderr (fds 3 and 4), also from a trap that fires
# while a step's output is redirected to its log.
exec 3>&1 4>&2
say() { printf 'fresh-check: %s\n' "$*" >&3; }
die() {
  printf 'fresh-check: error: %s\n' "$*" >&4
  # whatever failed, a full disk is worth saying (apt, the compiler and tests fail obscurely on one)
  local free
  free=$(free_kib)
  [ -z "$free" ] || ((free > 512 * 1024)) ||
    printf 'fresh-check: error: the disk holding %s is full (%d MiB free)\n' "$work" $((free / 1024)) >&4
  exit 1
}
elapsed() { echo "$((SECONDS - $1)) s"; }
free_kib() { df -Pk "$work" 2>/dev/null | awk 'NR == 2 { print $4 }'; }
# The commit under test, cloned (not copied: nothing untracked or uncommitted goes along).
clone_commit() { git clone --quiet --no-hardlinks "$repo" "$1" && git -C "$1" checkout --quiet --detach "$commit"; }

[ "$(id -u)" -eq 0 ] || die "needs root (debootstrap, chroot and mounts); run it as root"
case "$work" in /*) ;; *) work=$PWD/$work ;; esac
case "$cache" in /*) ;; *) cache=$PWD/$cache ;; esac
commit=$(git -C "$repo" rev-parse --verify --quiet "$rev^{commit}") || die "'$rev' is not a commit of $repo"
[ -z "$(git -C "$repo" status --porcelain --untracked-files=no)" ] ||
  say "note: the working tree has uncommitted changes; they are not part of the check (commit ${commit:0:12} is)"

# --- the work folder: stale mounts and roots of earlier runs, free space -------------------------
mkdir -p "$work" "$cache/archives/partial" "$cache/debootstrap"
mounts_under() { awk -v p="$1/" 'index($5, p) == 1 { print $5 }' /proc/self/mountinfo; }
stale=$(mounts_under "$work")
if [ -n "$stale" ]; then
  say "found mounts left under $work by an earlier run (not by this script's namespaces):"
  printf '  %s\n' $stale
  for m in $(printf '%s\n' $stale | sort -r); do umount -l "$m" 2>/dev/null || true; done
  stale=$(mounts_under "$work")
  [ -z "$stale" ] || die "could not unmount $(echo $stale); unmount them by hand (umount -l PATH) and run again"
  say "unmounted them"
fi
# Roots of runs that ended without cleaning up (kill -9, power loss); a running check's root
# (its pid file names a live process) is left alone.
for old in "$work"/root.* "$work"/containers.*; do
  [ -d "$old" ] || continue
  case "$old" in *.logs) continue ;; esac
  if [ -f "$old.pid" ] && kill -0 "$(cat "$old.pid")" 2>/dev/null; then continue; fi
  say "removing $old, left by an earlier run"
  rm -rf --one-file-system "$old"
  rm -f "$old.pid"
done
# logs of the last five runs are kept
{ ls -1dt "$work"/root.*.logs 2>/dev/null || true; } | tail -n +6 | xargs -r rm -rf
# Measured: 2.9 GiB at the peak of --docker --test, in the test (root, ParaView, build); the
# image store of --docker peaks at 1.5 GiB and is removed before the test starts.
need_kib=$((5 * 1024 * 1024))
free=$(free_kib)
((free >= need_kib)) ||
  die "only $((free / 1024)) MiB free in $work; a fresh root with the build needs about $((need_kib / 1024 / 1024)) GiB (free some space or pass --workdir)"

# --- host tools: installed here if missing, with a clear word if that cannot be done -----------
host_tools=(debootstrap:debootstrap unshare:util-linux git:git)
for m in "${modes[@]}"; do
  case "$m" in
    docker) host_tools+=(buildah:buildah podman:podman python3:python3) ;;
    demo) host_tools+=(python3:python3) ;;  # reads the demo's metrics.json
  esac
done
for t in "${host_tools[@]}"; do
  command -v "${t%%:*}" >/dev/null && continue
  say "${t%%:*} not found; installing Debian's ${t#*:} on this host"
  if ! { DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${t#*:}" >/dev/null 2>&1 ||
    { apt-get update -q >/dev/null 2>&1 && DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${t#*:}" >/dev/null 2>&1; }; }; then
    die "${t%%:*} is not installed and apt-get could not install '${t#*:}' (no network or no Debian mirror reachable?); install it by hand: apt-get install -y ${t#*:}"
  fi
done

root=$(mktemp -d "$work/root.XXXXXX")
chmod 755 "$root"  # it becomes /: mktemp's 0700 would lock every user but root out of the system
echo $$ >"$root.pid"
logs=$root.logs
mkdir -p "$logs"
storage="" child=""
cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  # unshare ignores SIGINT and SIGTERM while its child runs, and the namespace's PID 1 ignores
  # them too; SIGKILL to unshare makes --kill-child end PID 1, and with it the whole namespace.
  if [ -n "$child" ] && kill -0 "$child" 2>/dev/null; then kill -KILL "$child" 2>/dev/null; wait "$child" 2>/dev/null || true; fi
  # Processes chrooted into the root outside our namespaces (buildah run) are ended too.
  for p in /proc/[0-9]*; do
    [ "$(readlink "$p/root" 2>/dev/null)" = "$root" ] && kill -KILL "${p#/proc/}" 2>/dev/null
  done
  if [ -n "$(mounts_under "$root")" ]; then
    say "warning: mounts remain under $root; the root is left in place (unmount, then remove it)"
  elif ((keep)); then
    say "root kept at $root"
  else
    rm -rf --one-file-system "$root"
  fi
  rm -f "$root.pid"
  remove_storage
  exit "$rc"
}
# The image store of --docker (vfs: plain copies of every layer), gone as soon as the check is.
remove_storage() {
  [ -n "$storage" ] || return 0
  buildah --root "$storage/root" --runroot "$storage/run" --storage-driver vfs rm --all >/dev/null 2>&1 || true
  rm -rf --one-file-system "$storage" "$storage.pid"
  storage=""
}
trap cleanup EXIT
trap 'say "interrupted"; exit 130' INT
trap 'say "terminated"; exit 143' TERM

# Runs "$@" in the background and waits, so that a signal reaches our trap at once.
run_bg() {
  "$@" &
  child=$!
  local rc=0
  wait "$child" || rc=$?
  child=""
  return "$rc"
}

# Runs a command in its own mount and PID namespace; its mounts and processes end with it.
in_namespace() { run_bg unshare --mount --pid --fork --kill-child --propagation private -- "$@"; }

# --- bootstrap -----------------------------------------------------------------------------------
t=$SECONDS
say "bootstrapping Debian 12 (minbase) into $root from $mirror"
bootstrap() {
  in_namespace debootstrap --variant=minbase --cache-dir="$cache/debootstrap" bookworm "$root" "$mirror" \
    >"$logs/debootstrap.log" 2>&1
}
if ! bootstrap; then
  say "debootstrap failed; its last lines:"; tail -5 "$logs/debootstrap.log" | sed 's/^/  /' >&3
  (($(free_kib) > 512 * 1024)) || die "debootstrap failed: no space left in $work"
  say "retrying once in 10 s (a network error passes sometimes)"
  sleep 10
  rm -rf --one-file-system "$root"; mkdir -p "$root"; chmod 755 "$root"
  if ! bootstrap; then
    tail -5 "$logs/debootstrap.log" | sed 's/^/  /' >&4
    if grep -qiE 'resolv|connect|download|release file|Temporary failure|could not' "$logs/debootstrap.log"; then
      die "debootstrap could not download Debian 12 from $mirror twice: no network, or the mirror is unreachable (set --mirror or RECOAT_DEBIAN_MIRROR); full log: $logs/debootstrap.log"
    fi
    die "debootstrap failed twice; full log: $logs/debootstrap.log"
  fi
fi
# Network configuration as a freshly installed Debian 12 has it: main, updates and security.
cat >"$root/etc/apt/sources.list" <<EOF
deb $mirror bookworm main
deb $mirror bookworm-updates main
deb http://deb.debian.org/debian-security bookworm-security main
EOF
[ "$mirror" = http://deb.debian.org/debian ] || sed -i '$d' "$root/etc/apt/sources.list"  # a local mirror may have no security suite
cp /etc/resolv.conf "$root/etc/resolv.conf"
cp /etc/hosts "$root/etc/hosts"
say "bootstrap $(elapsed "$t") ($(du -sm "$root" | cut -f1) MiB)"

# --- docker: the bootstrapped root is the base image; the Dockerfile is built and run ------------
docker_check() {
  local t=$SECONDS
  storage=$(mktemp -d "$work/containers.XXXXXX")
  echo $$ >"$storage.pid"
  local store=(--root "$storage/root" --runroot "$storage/run" --storage-driver vfs)
  local ctx="$storage/context"
  clone_commit "$ctx"
  say "docker: importing the fresh root as localhost/recoat-base:bookworm"
  tar -C "$root" --numeric-owner --exclude=./proc/* --exclude=./sys/* --exclude=./dev/* -c . |
    podman "${store[@]}" import --quiet - localhost/recoat-base:bookworm >/dev/null
  say "docker: building docker/Dockerfile with buildah (chroot isolation); log: $logs/buildah.log"
  if ! run_bg buildah "${store[@]}" build --isolation chroot --layers=false \
    --build-arg BASE_IMAGE=localhost/recoat-base:bookworm --build-arg RUNTIME_IMAGE=localhost/recoat-base:bookworm \
    -f "$ctx/docker/Dockerfile" -t localhost/recoat:fresh-check "$ctx" >"$logs/buildah.log" 2>&1; then
    tail -20 "$logs/buildah.log" | sed 's/^/  /' >&2
    die "docker: the image did not build (full log: $logs/buildah.log)"
  fi
  say "docker: image built in $(elapsed "$t")"
  local ctr port
  ctr=$(buildah "${store[@]}" from --quiet localhost/recoat:fresh-check)
  port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
  buildah "${store[@]}" run --isolation chroot "$ctr" -- \
    recoat-server --host 127.0.0.1 --port "$port" --data /data --workers 1 >"$logs/server.log" 2>&1 &
  local server=$!
  local rc=0
  # (a file, not a here-document: a background command's standard input is /dev/null)
  cat >"$storage/job.py" <<'EOF'
import json, os, sys, time, urllib.request
base, spec, server = sys.argv[1], json.load(open(sys.argv[2])), int(sys.argv[3])
def call(method, path, body=None):
    req = urllib.request.Request(base + path, method=method, data=None if body is None else json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=10) as r:
        return json.loads(r.read())
for _ in range(300):
    try:
        health = call("GET", "/v1/health"); break
    except OSError:
        if not os.path.exists("/proc/%d" % server):
            sys.exit("fresh-check: docker: recoat-server in the image exited at its start")
        time.sleep(0.2)
else:
    sys.exit("fresh-check: docker: recoat-server in the image did not answer /v1/health within 60 s")
job = call("POST", "/v1/jobs", spec)
for _ in range(1200):
    job = call("GET", "/v1/jobs/" + job["id"])
    if job["state"] in ("succeeded", "failed", "cancelled"): break
    time.sleep(0.5)
assert job["state"] == "succeeded", job
m = call("GET", "/v1/jobs/%s/metrics" % job["id"])
total = spec.get("powder", {}).get("particles")
assert m["particles"]["total"] == total, (m["particles"], total)
assert 0 < m["packing_fraction"]["mean"] < 0.74, m["packing_fraction"]
print("fresh-check: docker: the image's recoat-server ran job %s to succeeded: %d particles, packing fraction %.3f"
      % (job["id"], m["particles"]["total"], m["packing_fraction"]["mean"]))
EOF
  run_bg python3 "$storage/job.py" "http://127.0.0.1:$port" "$ctx/tests/server/tiny.json" "$server" || rc=$?
  kill -TERM "$server" 2>/dev/null || true
  wait "$server" 2>/dev/null || true
  if ((rc)); then
    tail -20 "$logs/server.log" | sed 's/^/  /' >&2
    die "docker: the job in the image did not succeed (server log: $logs/server.log)"
  fi
  remove_storage
  say "docker $(elapsed "$t") in all"
}
# First, whatever the order given: the image's base must be the root as bootstrapped, untouched.
for m in "${modes[@]}"; do [ "$m" = docker ] && docker_check; done

# --- the README's commands in the root -------------------------------------------------------------
mkdir -p "$root/work"
clone_commit "$root/work/main"
[ -d "$repo/../shared" ] && cp -a "$repo/../shared" "$root/work/shared"

# Runs a shell command in the root: clean environment, proc/sys/dev mounted, the .deb cache bound.
in_root() {
  in_namespace bash -euc '
    r=$1 cache=$2; shift 2
    mount --bind "$r" "$r"  # / a mount point, as on a machine: unshare --propagation needs one
    mount -t proc proc "$r/proc"
    mount -t sysfs sysfs "$r/sys"
    # The host cgroup hierarchy, mounted as on a booted machine: slurmd (in the tests of the
    # Slurm executor) does not start without one, even with proctrack/linuxproc.
    if mountpoint -q /sys/fs/cgroup; then mount --rbind /sys/fs/cgroup "$r/sys/fs/cgroup"; fi
    mount --bind /dev "$r/dev"
    mount -t devpts -o newinstance,ptmxmode=0666 devpts "$r/dev/pts"
    mount -t tmpfs tmpfs "$r/dev/shm"
    mount --bind "$cache/archives" "$r/var/cache/apt/archives"
    exec chroot "$r" /usr/bin/env -i HOME=/root LANG=C.UTF-8 TERM=dumb \
      PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin "$@"' \
    _ "$root" "$cache" "$@"
}

for m in "${modes[@]}"; do
  case "$m" in
    test)
      t=$SECONDS
      say "running the README's test command in the root: cd /work/main && bash scripts/test.sh (RECOAT_WITH_PARAVIEW=1)"
      rc=0
      in_root RECOAT_WITH_PARAVIEW=1 bash -c 'cd /work/main && bash scripts/test.sh' > >(trap "" INT TERM; exec tee "$logs/test.log") 2>&1 || rc=$?
      sleep 1  # let tee write the last lines
      ((rc == 0)) || die "the README's test command failed in a fresh Debian 12 root (exit $rc; log: $logs/test.log)"
      grep -q "^test.sh: runner.results: ParaView opens" "$logs/test.log" ||
        die "the suite passed but the ParaView check did not run (no 'ParaView opens' line; log: $logs/test.log)"
      # A fresh root has everything the set-up installs: a test that skips itself here hides a gap.
      ! grep -q "(Skipped)" "$logs/test.log" ||
        die "the suite passed but skipped tests in the fresh root: $(grep -h '(Skipped)\|^test.sh: skipped' "$logs/test.log" | tr -s ' ' | tr '\n' ';')"
      say "test command passed in $(elapsed "$t"): $(grep '^test.sh: setup' "$logs/test.log" | tail -1)"
      ;;
    demo)
      t=$SECONDS
      say "running the README's main job in the root: cd /work/main && bash scripts/demo.sh"
      rc=0
      in_root bash -c 'cd /work/main && bash scripts/demo.sh' >"$logs/demo.log" 2>&1 || rc=$?
      tail -3 "$logs/demo.log" | sed 's/^/  /'
      ((rc == 0)) || die "the README's demo command failed in a fresh Debian 12 root (exit $rc; log: $logs/demo.log)"
      python3 -c 'import json, sys; m = json.load(open(sys.argv[1])); print("fresh-check: demo metrics: %d particles, packing fraction %.3f" % (m["particles"]["total"], m["packing_fraction"]["mean"]))' \
        "$root/work/main/quick-output/metrics.json" || die "the demo wrote no readable quick-output/metrics.json"
      say "demo command passed in $(elapsed "$t")"
      ;;
  esac
done
say "all checks passed (${modes[*]}) on commit ${commit:0:12}"
