#!/usr/bin/env bash
# Issue 14's measurements of streamed visibility (docs/performance.md, "Scale"): a large binary PLY
# of xyz floats from the streaming sampler, the disk's sequential read rate (dd, O_DIRECT), then
# `pointvis visible --stream` with one and 16 views at 1024^2 in both modes from the page cache
# (peak RSS by /usr/bin/time -v), one run with the file evicted from the page cache, the MPI run
# with R = 2 against R = 1 (same masks), and the per-pixel allreduce's time for R = 2..4.
#
#   bench/stream_scale.sh BUILD_DIR WORK_DIR [POINTS]     (POINTS default 1000000000: 12 GB)
#
# Needs a build with POINTVIS_MPI=ON for the MPI rows (skipped otherwise, and said so), about
# 12 bytes per point plus 2.2 GB of free disk in WORK_DIR, and a while: run it once, niced, on a
# quiet machine. Everything it writes under WORK_DIR is removed at the end.
set -euo pipefail
build=$(cd "$1" && pwd)
work=$2
points=${3:-1000000000}
repo=$(cd "$(dirname "$0")/.." && pwd)
pv="$build/cli/pointvis"
mkdir -p "$work"
work=$(cd "$work" && pwd)
big="$work/big.ply"
log="$work/stream_scale.log"
cleanup() { rm -rf "$big" "$work"/out_* "$work"/cams*.json "$work"/small.ply "$work"/time_*.txt; }
trap cleanup EXIT

say() { echo "$*" | tee -a "$log"; }
: >"$log"
say "# stream_scale.sh $(date -u +%FT%TZ), $points points"
say "machine: $(nproc) cores, $(free -g | awk '/Mem:/{print $2}') GiB, load $(cut -d' ' -f1-3 /proc/loadavg)"
df -h "$work" | tee -a "$log"

# Cameras: 16 around the dragon at 1024^2 (and the first alone), in the --cameras format.
python3 - "$work" <<'EOF'
import json, math, sys
cams = []
for k in range(16):
    a = 2 * math.pi * k / 16
    cams.append({"width": 1024, "height": 1024, "fov_y_deg": 40, "target": [-0.01, 0.12, 0],
                 "eye": [0.28 * math.cos(a), 0.12 + 0.2 * math.sin(3 * a), 0.28 * math.sin(a)]})
json.dump(cams, open(sys.argv[1] + "/cams16.json", "w"))
json.dump(cams[:1], open(sys.argv[1] + "/cams1.json", "w"))
EOF

t0=$(date +%s.%N)
"$pv" sample "$repo/data/dragon_res2.ply" -n "$points" --no-normals -o "$big" -q
t1=$(date +%s.%N)
say "sample: $(ls -l "$big" | awk '{print $5}') bytes in $(echo "$t1 - $t0" | bc) s"

# The disk's sequential read rate, bypassing the page cache.
say "dd (O_DIRECT): $(dd if="$big" of=/dev/null bs=16M iflag=direct 2>&1 | tail -1)"

# One run: its wall time, peak RSS and per-pass rates (views.json), appended as a table row.
run() {  # name views mode [extra args]
  local name=$1 views=$2 mode=$3
  shift 3
  local out="$work/out_$name"
  rm -rf "$out"
  /usr/bin/time -v -o "$work/time_$name.txt" "$pv" visible "$big" --cameras "$work/cams$views.json" --out-dir "$out" \
    --stream --mode "$mode" -q "$@"
  local rss wall
  rss=$(awk -F: '/Maximum resident/{gsub(/ /,"",$2); print $2}' "$work/time_$name.txt")
  wall=$(awk '/Elapsed \(wall clock\)/{print $NF}' "$work/time_$name.txt")
  python3 - "$out/views.json" "$name" "$views" "$mode" "$rss" "$wall" <<'EOF' | tee -a "$log"
import json, sys
j = json.load(open(sys.argv[1])); s = j["stream"]; n = s["points"]
rate = lambda ms: "%.1f" % (n / (ms / 1000) / 1e6) if ms > 0 else "-"
print("| %s | %s | %s | %.1f | %s | %s | %s | %d | %.2f | %s |" % (
    sys.argv[2], sys.argv[3], sys.argv[4], s["ms_total"] / 1000, rate(s["ms_spacing"]), rate(s["ms_pass1"]),
    rate(s["ms_pass2"]), s["file_passes"], int(sys.argv[5]) / 1048576, sys.argv[6]))
EOF
}

say ""
say "| run | views | mode | s | spacing pass M pts/s | pass 1 M pts/s | pass 2 M pts/s | passes | peak RSS GiB | wall |"
say "|---|---:|---|---:|---:|---:|---:|---:|---:|---|"
cat "$big" >/dev/null  # into the page cache
run cached-1-pixel 1 pixel
run cached-1-surface 1 surface
run cached-16-pixel 16 pixel
run cached-16-surface 16 surface
# The same file evicted from the page cache (posix_fadvise DONTNEED through dd), then read from disk.
dd if="$big" iflag=nocache count=0 status=none
run disk-1-pixel 1 pixel
cmp -s "$work/out_disk-1-pixel/view_0000.bits" "$work/out_cached-1-pixel/view_0000.bits" && say "disk run: same mask as cached"

if ldd "$pv" | grep libmpi >/dev/null; then
  mpi=(mpirun --oversubscribe --allow-run-as-root)
  cat "$big" >/dev/null
  for r in 1 2; do
    rm -rf "$work/out_mpi$r"
    t0=$(date +%s.%N)
    "${mpi[@]}" -n $r "$pv" visible "$big" --cameras "$work/cams1.json" --out-dir "$work/out_mpi$r" --stream --mode pixel -q \
      --distribute points
    t1=$(date +%s.%N)
    same=$(cmp -s "$work/out_mpi$r/view_0000.bits" "$work/out_cached-1-pixel/view_0000.bits" && echo same || echo DIFFERENT)
    say "mpirun -n $r, 1 view, pixel: $(echo "$t1 - $t0" | bc) s, mask $same as the single process; $(python3 -c "import json,sys; j=json.load(open(sys.argv[1])); print(j['mpi'], {k: round(v) for k, v in j['stream'].items() if k.startswith('ms')})" "$work/out_mpi$r/views.json")"
  done
  # The 16-view run under mpirun -n 2: every mask against the single process's.
  rm -rf "$work/out_mpi16"
  t0=$(date +%s.%N)
  "${mpi[@]}" -n 2 "$pv" visible "$big" --cameras "$work/cams16.json" --out-dir "$work/out_mpi16" --stream --mode pixel -q \
    --distribute points
  t1=$(date +%s.%N)
  differ=0
  for k in $(seq -f %04g 0 15); do
    cmp -s "$work/out_mpi16/view_$k.bits" "$work/out_cached-16-pixel/view_$k.bits" || differ=$((differ + 1))
  done
  say "mpirun -n 2, 16 views, pixel: $(echo "$t1 - $t0" | bc) s, $((16 - differ)) of 16 masks the same as the single process's"
  # The allreduce alone (bench/mpi/allreduce_bench.cpp), then inside runs: 16 views of 1024^2 on a
  # small cloud, its time as rank 0 saw it.
  for r in 2 3 4; do
    say "raw $("${mpi[@]}" -n $r "$build/bench/pointvis_mpi_allreduce_bench" 16 1048576 5)"
  done
  "$pv" sample "$repo/data/dragon_res2.ply" -n 1000000 --no-normals -o "$work/small.ply" -q
  for mode in pixel surface; do
    for r in 2 3 4; do
      rm -rf "$work/out_ar"
      "${mpi[@]}" -n $r "$pv" visible "$work/small.ply" --cameras "$work/cams16.json" --out-dir "$work/out_ar" --stream \
        --mode $mode -q --distribute points --point-spacing 0.0002
      say "allreduce, $mode, R = $r: $(python3 -c "import json,sys; m=json.load(open(sys.argv[1]))['mpi']; print('%d bytes per process in %.1f ms' % (m['bytes_allreduced'], m['ms_allreduce']))" "$work/out_ar/views.json")"
    done
  done
else
  say "MPI rows skipped: $pv was built without POINTVIS_MPI"
fi
say "load at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
