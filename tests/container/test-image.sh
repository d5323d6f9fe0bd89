#!/usr/bin/env bash
# Container test: builds the repository's Dockerfile with podman (no Docker engine here), runs the
# image on a free loopback port and checks what issue 3 asks of it: /api/health and / answer, the
# dashboard's own files are served, the HEALTHCHECK passes, the process is not root, and
# `podman stop` ends it promptly through SIGTERM (not the SIGKILL after the grace period).
#
# Podman setup as in ../shared/NOTES.md: runc as the runtime and default ulimits in a
# containers.conf of our own (crun fails on this machine's cgroups; without the ulimits `podman
# run` fails on setrlimit), and a debian:bookworm-slim made locally with debootstrap, so that
# `podman build --pull=never` builds the Dockerfile unchanged.
#
# Usage: tests/container/test-image.sh [--prepare-base]
#   --prepare-base  only make the base image (if missing) and exit.
# Environment:
#   CDNC_CONTAINER_WORKDIR  scratch directory (default: <repo>/build/container); ctest sets it
#   CDNC_IMAGE              tag to build (default: cdnc)
#   CDNC_STOP_LIMIT         seconds `podman stop -t 5` may take (default: 5)
#   CDNC_BUILD_CA           CA bundle handed to the build's npm step as secret npm_ca
#                           (default: /etc/ssl/certs/ca-certificates.crt, if present)
# Needs root and: podman buildah runc debootstrap curl (apt-get install -y ...).
# Exit status: 0 when every check passed, 1 otherwise.
set -uo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
work=${CDNC_CONTAINER_WORKDIR:-$repo/build/container}
image=${CDNC_IMAGE:-cdnc}
stop_limit=${CDNC_STOP_LIMIT:-5}
base=docker.io/library/debian:bookworm-slim
container=cdnc-test-$$
web_root=/usr/local/share/cdnc/web   # where `cmake --install` puts web/ (prefix /usr/local)

failures=0
pass() { echo "PASS: $*"; }
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
die() { echo "FAIL: $*"; echo "RESULT: FAIL (container test aborted)"; exit 1; }
now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.2f", b - a }'; }

# ---- prerequisites --------------------------------------------------------------------------
[[ $(id -u) -eq 0 ]] || die "must run as root (debootstrap and rootful podman); got uid $(id -u)"
export PATH=$PATH:/usr/sbin:/sbin
for tool in podman buildah runc debootstrap curl; do
  command -v "$tool" >/dev/null ||
    die "$tool not found: apt-get install -y podman buildah runc debootstrap curl"
done
mkdir -p "$work" || die "cannot create $work"

cat >"$work/containers.conf" <<'EOF'
[containers]
default_ulimits = ["nofile=20000:20000", "nproc=4096:4096"]
[engine]
runtime = "runc"
EOF
export CONTAINERS_CONF=$work/containers.conf
echo "INFO: CONTAINERS_CONF=$CONTAINERS_CONF, scratch $work, image $image"

# ---- base image (cached in podman's storage) -----------------------------------------------
if podman image exists "$base"; then
  echo "INFO: $base already present, debootstrap skipped"
else
  mirror=$(awk '/^URIs:/ { print $2; exit }' /etc/apt/sources.list.d/debian.sources 2>/dev/null)
  [[ -n $mirror ]] || mirror=$(awk '$1 == "deb" { print $2; exit }' /etc/apt/sources.list 2>/dev/null)
  [[ -n $mirror ]] || mirror=http://deb.debian.org/debian
  echo "INFO: making $base with debootstrap --variant=minbase bookworm from $mirror"
  rootfs=$work/rootfs
  rm -rf "$rootfs"
  t0=$(now)
  debootstrap --variant=minbase bookworm "$rootfs" "$mirror" >"$work/debootstrap.log" 2>&1 || {
    tail -n 30 "$work/debootstrap.log"
    die "debootstrap failed (log: $work/debootstrap.log)"
  }
  # Slim it the way Debian's -slim images are: no package cache or lists, and dpkg leaves out
  # documentation, man pages and translations (kept: copyright files).
  rm -rf "$rootfs"/var/cache/apt/archives/*.deb "$rootfs"/var/cache/apt/*.bin \
    "$rootfs"/var/lib/apt/lists/* "$rootfs"/usr/share/man/* "$rootfs"/usr/share/info/* \
    "$rootfs"/usr/share/locale/* "$rootfs"/var/log/*.log
  find "$rootfs"/usr/share/doc -mindepth 1 -not -name copyright -not -type d -delete
  printf '%s\n' 'path-exclude /usr/share/doc/*' 'path-include /usr/share/doc/*/copyright' \
    'path-exclude /usr/share/man/*' 'path-exclude /usr/share/info/*' \
    'path-exclude /usr/share/locale/*' >"$rootfs"/etc/dpkg/dpkg.cfg.d/docker
  clean='"rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"'
  printf '%s\n' "DPkg::Post-Invoke { $clean; };" "APT::Update::Post-Invoke { $clean; };" \
    'Dir::Cache::pkgcache "";' 'Dir::Cache::srcpkgcache "";' >"$rootfs"/etc/apt/apt.conf.d/docker-clean
  echo 'Acquire::Languages "none";' >"$rootfs"/etc/apt/apt.conf.d/docker-no-languages
  tar -C "$rootfs" -c . | podman import - localhost/bookworm-min >>"$work/debootstrap.log" 2>&1 ||
    die "podman import of the debootstrap tree failed (log: $work/debootstrap.log)"
  podman tag localhost/bookworm-min "$base" || die "podman tag $base failed"
  rm -rf "$rootfs"
  echo "INFO: base image made in $(elapsed "$t0" "$(now)") s"
fi
pass "base image $base present"
[[ ${1:-} == --prepare-base ]] && exit 0

# ---- build ----------------------------------------------------------------------------------
# --format docker: the OCI image format has no HEALTHCHECK, podman would drop it with a warning.
# This machine reaches the npm registry through a TLS-intercepting proxy whose CA is only in the
# host's bundle: hand it to the build as a secret (the Dockerfile's npm step uses it if given).
build_args=(--pull=never --format docker -t "$image" -f "$repo/Dockerfile")
host_ca=${CDNC_BUILD_CA:-/etc/ssl/certs/ca-certificates.crt}
[[ -s $host_ca ]] && build_args+=(--secret "id=npm_ca,src=$host_ca")
echo "INFO: podman build ${build_args[*]} $repo (log: $work/build.log)"
t0=$(now)
if podman build "${build_args[@]}" "$repo" >"$work/build.log" 2>&1; then
  build_s=$(elapsed "$t0" "$(now)")
  pass "image built in $build_s s"
else
  grep -E '^(STEP|COMMIT)' "$work/build.log"
  echo "---- last lines of $work/build.log ----"
  tail -n 60 "$work/build.log"
  die "podman build failed after $(elapsed "$t0" "$(now)") s"
fi
size=$(podman image inspect --format '{{.Size}}' "$image")
echo "INFO: image size $size bytes ($(awk -v s="$size" 'BEGIN { printf "%.1f MB", s / 1e6 }'))"

user=$(podman image inspect --format '{{.Config.User}}' "$image")
if [[ -n $user && ${user%%:*} != root && ${user%%:*} != 0 ]]; then
  pass "image runs as user '$user'"
else
  fail "image User is '${user:-<unset>}', expected a non-root user"
fi
healthcheck=$(podman image inspect --format '{{if .Config.Healthcheck}}{{.Config.Healthcheck.Test}}{{end}}' "$image" 2>/dev/null)
if [[ -n $healthcheck ]]; then
  pass "image has a HEALTHCHECK: $healthcheck"
else
  fail "image has no HEALTHCHECK"
fi

# ---- run ------------------------------------------------------------------------------------
stream_pid=
cleanup() {
  [[ -n $stream_pid ]] && kill "$stream_pid" 2>/dev/null
  if podman container exists "$container" 2>/dev/null; then
    podman rm -f -t 0 "$container" >/dev/null 2>&1 || echo "WARN: could not remove $container"
  fi
}
trap cleanup EXIT
trap 'echo "FAIL: interrupted"; exit 1' INT TERM HUP

free_port() {
  /usr/bin/python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])' 2>/dev/null && return
  local p
  for _ in $(seq 100); do
    p=$((20000 + RANDOM % 40000))
    (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null || { echo "$p"; return; }
  done
  return 1
}
# Containers left by an earlier run that was killed (e.g. by the ctest timeout) before its trap.
for stale in $(podman ps -a --format '{{.Names}}' | grep -E '^cdnc-test-[0-9]+$'); do
  kill -0 "${stale#cdnc-test-}" 2>/dev/null ||
    { podman rm -f -t 0 "$stale" >/dev/null 2>&1 && echo "INFO: removed stale container $stale"; }
done

port=$(free_port) || die "no free loopback port found"
base_url=http://127.0.0.1:$port

# Without systemd podman cannot set up the healthcheck timer and says so on stderr (harmless:
# the check is run by hand below), hence the log file.
podman run -d --name "$container" -p "127.0.0.1:$port:8080" "$image" >/dev/null 2>"$work/run.err" ||
  { cat "$work/run.err"; die "podman run failed"; }
echo "INFO: container $container from $image on 127.0.0.1:$port -> 8080"

show_logs() { echo "---- podman logs $container ----"; podman logs "$container" 2>&1 | tail -n 40; }

# GET url -> status in $code, body in $work/body, headers in $work/headers.
get() {
  code=$(curl -sS --max-time 5 -o "$work/body" -D "$work/headers" -w '%{http_code}' "$1" 2>"$work/curl.err") ||
    code=000
}

t0=$(now)
up=0
for _ in $(seq 120); do   # up to ~30 s
  get "$base_url/api/health"
  [[ $code == 200 ]] && { up=1; break; }
  [[ $(podman inspect --format '{{.State.Running}}' "$container" 2>/dev/null) == true ]] || break
  sleep 0.25
done
if ((up)); then
  pass "GET /api/health answered 200 after $(elapsed "$t0" "$(now)") s"
else
  show_logs
  die "GET /api/health never answered 200 (last: $code $(cat "$work/curl.err" 2>/dev/null))"
fi
if grep -Eq '"status"[[:space:]]*:[[:space:]]*"ok"' "$work/body"; then
  pass "/api/health body has status ok: $(head -c 200 "$work/body")"
else
  fail "/api/health body lacks \"status\":\"ok\": $(head -c 200 "$work/body")"
fi

# The image binds 0.0.0.0 and was given no token, so the server made one and logged the sign-in
# URL once (docs/operations.md, "Access control"): the API refuses requests without it. From
# here on every curl sends it, through the .curlrc in $CURL_HOME.
take_token() {
  token=$(podman logs "$container" 2>&1 | sed -nE 's|.*open the dashboard at http://[^/]+/\?token=([0-9a-f]+).*|\1|p' | tail -n 1)
  [[ -n $token ]] || { show_logs; die "the container logged no sign-in URL"; }
  printf 'header = "Authorization: Bearer %s"\n' "$token" >"$work/.curlrc"
}
export CURL_HOME=$work
rm -f "$work/.curlrc"
get "$base_url/api/runs"
if [[ $code == 401 ]]; then pass "GET /api/runs without a token is 401"; else fail "GET /api/runs without a token gave $code"; fi
take_token
pass "the container logged its sign-in URL (a ${#token}-digit token)"
get "$base_url/"
if [[ $code == 200 ]] && grep -iq '^content-type:[[:space:]]*text/html' "$work/headers" &&
  grep -Eiq '<(!doctype html|html)' "$work/body"; then
  pass "GET / is 200 text/html ($(wc -c <"$work/body") bytes)"
else
  fail "GET / gave $code, $(grep -i '^content-type' "$work/headers" | tr -d '\r'), body starts: $(head -c 120 "$work/body")"
fi
# Every file the dashboard loads by a relative path must be served: what index.html references
# (src=, href=) and, transitively, what its ES modules import (this reaches the vendored uPlot).
refs() {   # refs FILE KIND -> referenced paths, one a line
  case $2 in
    html) grep -Eo '(src|href)="[^"#?]+"' "$1" | sed -E 's/^[a-z]+="//; s/"$//' ;;
    js) grep -Eo "(from|import)[[:space:]]*\(?[[:space:]]*['\"][^'\"]+['\"]" "$1" |
      sed -E "s/^[^'\"]*['\"]//; s/['\"]$//" ;;
  esac
}
queue=(index.html)
declare -A seen=([index.html]=1)
cp "$work/body" "$work/asset"
kind=html
while ((${#queue[@]})); do
  asset=${queue[0]}
  queue=("${queue[@]:1}")
  if [[ $asset != index.html ]]; then
    get "$base_url/$asset"
    if [[ $code == 200 && -s $work/body ]]; then
      pass "GET /$asset is 200, $(wc -c <"$work/body") bytes"
    else
      fail "GET /$asset (referenced by the dashboard) gave $code"
      continue
    fi
    cp "$work/body" "$work/asset"
  fi
  case $asset in *.html) kind=html ;; *.js | *.mjs) kind=js ;; *) continue ;; esac
  dir=$(dirname "/$asset")
  while IFS= read -r ref; do
    [[ -z $ref || $ref =~ ^([a-zA-Z][a-zA-Z0-9+.-]*:|//|/api/) ]] && continue
    [[ $ref == /* ]] || ref=$dir/$ref
    ref=$(realpath -m "$ref")
    ref=${ref#/}
    [[ -n $ref && -z ${seen[$ref]:-} ]] || continue
    seen[$ref]=1
    queue+=("$ref")
  done < <(refs "$work/asset" "$kind")
done
((${#seen[@]} > 1)) || fail "index.html references no local files (is it the dashboard?)"

get "$base_url/api/config"
if [[ $code == 200 ]]; then pass "GET /api/config is 200"; else fail "GET /api/config gave $code"; fi
# The server found its web root from its install prefix (the image passes no --web-root).
for path in /api/openapi.json /api/docs /metrics vendor/swagger-ui/swagger-ui-bundle.js; do
  get "$base_url/${path#/}"
  if [[ $code == 200 && -s $work/body ]]; then pass "GET /${path#/} is 200"; else fail "GET /${path#/} gave $code"; fi
done
volumes=$(podman image inspect --format '{{range $k, $v := .Config.Volumes}}{{$k}} {{end}}' "$image")
if [[ $volumes == *"/data"* ]]; then pass "image declares VOLUME /data"; else fail "no VOLUME /data (got '$volumes')"; fi

# A run that finishes before the restart below: it must come back identical.
kept_id=
code=$(curl -sS --max-time 5 -o "$work/body" -w '%{http_code}' -H 'Content-Type: application/json' \
  -d '{"trajectory": {"duration": 4}}' "$base_url/api/runs" 2>"$work/curl.err") || code=000
kept_id=$(sed -nE 's/.*"id"[[:space:]]*:[[:space:]]*"([^"]+)".*/\1/p' "$work/body")
for _ in $(seq 100); do
  get "$base_url/api/runs/$kept_id"
  grep -q '"status":"done"' "$work/body" && break
  sleep 0.1
done
get "$base_url/api/runs/$kept_id/result"
kept_result=$(md5sum <"$work/body")
if [[ $code == 200 ]]; then pass "run $kept_id done before the restart"; else fail "run $kept_id result gave $code"; fi

# Engine mujoco in the image (docs/plant.md): MuJoCo's runtime library is there and drives a run.
code=$(curl -sS --max-time 30 -o "$work/body" -w '%{http_code}' -H 'Content-Type: application/json' \
  -d '{"controller": {"kind": "kanayama"}, "trajectory": {"duration": 8}, "plant": {"engine": "mujoco"}}' \
  "$base_url/api/simulate" 2>"$work/curl.err") || code=000
if [[ $code == 200 ]] && grep -q '"outcome":"completed"' "$work/body" && grep -q 'plant.engine mujoco' "$work/body"; then
  pass "POST /api/simulate on engine mujoco completed in the image"
else
  fail "POST /api/simulate on engine mujoco gave $code: $(head -c 300 "$work/body")"
fi

uid=$(podman exec "$container" id -u 2>&1)
if [[ $uid =~ ^[0-9]+$ && $uid -ne 0 ]]; then
  pass "podman exec id -u is $uid (not root)"
else
  fail "podman exec id -u gave '$uid'"
fi
pid1_uid=$(podman exec "$container" awk '/^Uid:/ { print $2 }' /proc/1/status 2>&1)
pid1=$(podman exec "$container" cat /proc/1/cmdline 2>/dev/null | tr '\0' ' ')
if [[ $pid1 == *cdnc-server* && $pid1_uid =~ ^[0-9]+$ && $pid1_uid -ne 0 ]]; then
  pass "PID 1 is the server, uid $pid1_uid: $pid1"
else
  fail "PID 1 is '$pid1' with uid '$pid1_uid', expected cdnc-server as non-root"
fi
if podman exec "$container" test -d "$web_root" 2>/dev/null; then
  pass "web root $web_root present in the image"
else
  fail "web root $web_root missing in the image"
fi

# The image's own HEALTHCHECK command, run now (podman has no timer here without systemd)...
if out=$(podman healthcheck run "$container" 2>&1); then
  pass "podman healthcheck run: ${out:-healthy}"
else
  fail "podman healthcheck run failed: $out"
fi
# ...and the same command where nothing listens on 8080: it must report unhealthy.
hc=()
while IFS= read -r -d '' word; do hc+=("$word"); done < <(podman image inspect \
  --format '{{range .Config.Healthcheck.Test}}{{.}}{{"\x00"}}{{end}}' "$image")
case ${hc[0]:-} in
  CMD) hc=("${hc[@]:1}") ;;
  CMD-SHELL) hc=(/bin/sh -c "${hc[1]}") ;;
  *) hc=() ;;
esac
if ((${#hc[@]})); then
  if podman run --rm --network none --no-healthcheck --entrypoint "${hc[0]}" "$image" \
    "${hc[@]:1}" >/dev/null 2>&1; then
    fail "the HEALTHCHECK command succeeds with no server running"
  else
    pass "the HEALTHCHECK command fails with no server running"
  fi
fi

# ---- stop -----------------------------------------------------------------------------------
# With a run streaming its events in real time, so that stopping has an open stream to end.
stream_open=0
code=$(curl -sS --max-time 5 -o "$work/body" -w '%{http_code}' -H 'Content-Type: application/json' \
  -d '{"realtime_factor": 1}' "$base_url/api/runs" 2>"$work/curl.err") || code=000
run_id=$(sed -nE 's/.*"id"[[:space:]]*:[[:space:]]*"([^"]+)".*/\1/p' "$work/body")
if [[ $code == 201 && -n $run_id ]]; then
  pass "POST /api/runs is 201, run $run_id"
  : >"$work/events"
  curl -sSN --max-time 60 "$base_url/api/runs/$run_id/events" >"$work/events" 2>/dev/null &
  stream_pid=$!
  for _ in $(seq 100); do   # up to ~10 s for the first sample
    grep -q '^event: sample' "$work/events" && { stream_open=1; break; }
    sleep 0.1
  done
  if ((stream_open)); then
    pass "GET /api/runs/$run_id/events streams ($(grep -c '^event:' "$work/events") events so far)"
  else
    fail "no sample event on /api/runs/$run_id/events within 10 s"
  fi
else
  fail "POST /api/runs gave $code: $(head -c 200 "$work/body")"
fi

t0=$(now)
podman stop -t 5 "$container" >/dev/null 2>>"$work/run.err" || fail "podman stop returned an error"
t1=$(now)
stop_s=$(elapsed "$t0" "$t1")
exit_code=$(podman inspect --format '{{.State.ExitCode}}' "$container" 2>/dev/null)
running=$(podman inspect --format '{{.State.Running}}' "$container" 2>/dev/null)
finished=$(podman inspect --format '{{.State.FinishedAt.UnixNano}}' "$container" 2>/dev/null)
exit_s=$(awk -v a="$t0" -v f="$finished" 'BEGIN { printf "%.2f", f / 1e9 - a }')
if [[ $running == false ]] && awk -v s="$stop_s" -v l="$stop_limit" 'BEGIN { exit !(s < l) }'; then
  pass "podman stop -t 5 took $stop_s s (< $stop_limit s; the server exited $exit_s s after the stop began), exit code $exit_code"
else
  fail "podman stop -t 5 took $stop_s s (limit $stop_limit s), running=$running, exit code $exit_code"
fi
if [[ $exit_code == 0 ]]; then
  pass "the server exited with status 0 on SIGTERM"
else
  fail "the server exited with status $exit_code (137: killed, SIGTERM was not handled in time)"
fi
if ((stream_open)); then
  for _ in $(seq 30); do kill -0 "$stream_pid" 2>/dev/null || break; sleep 0.1; done
  if kill -0 "$stream_pid" 2>/dev/null; then
    fail "the event stream was still open 3 s after the container stopped"
  else
    pass "the open event stream ended with the server ($(grep -c '^event:' "$work/events") events received)"
  fi
fi
# Runs live in the volume: the same container started again lists them.
if podman start "$container" >/dev/null 2>>"$work/run.err"; then
  up=0
  for _ in $(seq 120); do
    get "$base_url/api/health"
    [[ $code == 200 ]] && { up=1; break; }
    sleep 0.25
  done
  if ((up)); then
    take_token   # a new process made a new token: sessions and generated tokens end on restart
    get "$base_url/api/runs/$kept_id/result"
    if [[ $code == 200 && $(md5sum <"$work/body") == "$kept_result" ]]; then
      pass "after a restart run $kept_id has the same result (kept in /data)"
    else
      fail "after a restart run $kept_id gave $code or a different result"
    fi
    if [[ -n ${run_id:-} ]]; then
      get "$base_url/api/runs/$run_id"
      if grep -q '"status":"cancelled"' "$work/body"; then
        pass "the run streaming at the stop is listed as cancelled after the restart"
      else
        fail "run $run_id after the restart: $(head -c 200 "$work/body")"
      fi
    fi
  else
    fail "the restarted container never answered /api/health"
  fi
  podman stop -t 5 "$container" >/dev/null 2>&1
else
  fail "podman start of the stopped container failed: $(tail -n 3 "$work/run.err")"
fi
if ((failures)); then show_logs; fi

echo "INFO: times: build ${build_s} s, stop ${stop_s} s; image size $size bytes"
if ((failures)); then
  echo "RESULT: FAIL ($failures check(s) failed)"
  exit 1
fi
echo "RESULT: PASS"
