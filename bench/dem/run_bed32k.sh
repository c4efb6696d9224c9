#!/usr/bin/env bash
# run_bed32k.sh -- ArmorFlow's DEM engine against LIGGGHTS on the bed32k case, in one run, one
# after the other (the machines are shared and noisy: compare the ratio, not absolute numbers).
#
#   bench/dem/run_bed32k.sh                 # full: settle 40000, time 3 x 5000 steps, 1 and 2 threads/ranks
#   NSETTLE=4000 NTIMED=500 NREP=1 bench/dem/run_bed32k.sh   # smoke test (bed not settled)
#   BENCH=/path/to/bench_bed32k  SKIP_LIGGGHTS=1  SKIP_CLUMPS=1  WORK=/tmp/dir
#   STATE_DIR=/tmp/states            # reuse settled beds saved there by an earlier run (ours only)
#
# Ours: bench_bed32k (settles once, then restores the settled state for every timed repeat).
# LIGGGHTS: a copy of shared/peers/dem/ run by its run.sh (IDLE_WAIT=0, MAX_TRIES=1; its figure is
# LIGGGHTS's own "Loop time" of each 5000-step phase-2 run).
# Printed: median loop time of the repeats, particle-steps/s (N * steps / s), and ours / LIGGGHTS.
# Ours runs with OMP_WAIT_POLICY=passive (override by setting it): on a shared, oversubscribed host
# spinning OpenMP threads steal the core from the thread everyone waits for (measured: 2 threads
# 59 s → 9.5 s per 1000 steps under a load of 4). LIGGGHTS runs pure MPI (OMP_NUM_THREADS=1).
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
BENCH=${BENCH:-$ROOT/build-dem/bench/dem/bench_bed32k}
SHARED=${SHARED:-$ROOT/../shared}
NSETTLE=${NSETTLE:-40000}
NTIMED=${NTIMED:-5000}
NREP=${NREP:-3}
WORK=${WORK:-$(mktemp -d /tmp/run_bed32k.XXXXXX)}
STATE_DIR=${STATE_DIR:-$WORK}
mkdir -p "$WORK" "$STATE_DIR"
[ -x "$BENCH" ] || { echo "bench_bed32k not found at $BENCH (build target bench_bed32k or set BENCH)" >&2; exit 2; }

echo "# run_bed32k  $(date -u '+%Y-%m-%d %H:%M:%S UTC')  host: $(getconf _NPROCESSORS_ONLN) cores, $(lscpu | sed -n 's/^Model name: *//p' | head -1)"
echo "# load before start: $(cut -d' ' -f1-3 /proc/loadavg)   logs in $WORK"

median() { sort -g | awk '{a[NR]=$1} END{ if (NR%2) print a[(NR+1)/2]; else print (a[NR/2]+a[NR/2+1])/2 }'; }

# ours: RESULT <case> threads=T rep=R balls=N steps=S seconds=X ...
ours() {  # $1 = case name, rest = extra args
  local name=$1; shift
  OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive} OMP_PROC_BIND=false "$BENCH" --settle "$NSETTLE" --timed "$NTIMED" --reps "$NREP" --threads "1 2" \
      --state "$STATE_DIR/$name-$NSETTLE.state" "$@" \
      | tee "$WORK/$name.txt" >&2
  for t in 1 2; do
    local n s med
    n=$(awk -v t=$t '$1=="RESULT" && $3=="threads="t {split($5,a,"="); print a[2]; exit}' "$WORK/$name.txt")
    med=$(awk -v t=$t '$1=="RESULT" && $3=="threads="t {split($7,a,"="); print a[2]}' "$WORK/$name.txt" | median)
    echo "$name $t $n $NTIMED $med"
  done
}

ROWS=()
while read -r row; do ROWS+=("ours:$row"); done < <(ours bed32k)
if [ -z "${SKIP_CLUMPS:-}" ]; then
  while read -r row; do ROWS+=("ours:$row"); done < <(ours bed32k_dimers --clumps)
fi

if [ -z "${SKIP_LIGGGHTS:-}" ]; then
  dpkg -l liggghts 2>/dev/null | grep -q '^ii' || { echo "liggghts is not installed (apt-get install -y liggghts)" >&2; exit 2; }
  PEER="$WORK/peer"
  rm -rf "$PEER"; mkdir -p "$PEER"; cp "$SHARED/peers/dem/"* "$PEER/"; chmod -R u+w "$PEER"
  (cd "$PEER" && CODES=liggghts RANKS="1 2" NSETTLE=$NSETTLE NTIMED=$NTIMED NREP=$NREP IDLE_WAIT=0 \
       MAX_TRIES=1 WORK="$PEER/logs" ./run.sh) | tee "$WORK/liggghts.txt" >&2
  # Table rows: code ranks N steps ... | ... | all_reps_s | ...
  while read -r code np n steps allt; do
    med=$(echo "$allt" | tr ',' '\n' | median)
    ROWS+=("peer:liggghts $np $n $steps $med")
  done < <(awk '$1=="liggghts" && $2 ~ /^[0-9]+$/ {split($0,p,"|"); split(p[3],q," "); print $1, $2, $3, $4, q[1]}' "$WORK/liggghts.txt")
fi

echo
printf '%-16s %8s %7s %6s %10s %13s %13s\n' case threads N steps median_s pstep/s pstep/s/core
declare -A RATE
for r in "${ROWS[@]}"; do
  set -- ${r#*:}
  rate=$(awk -v n="$3" -v s="$4" -v t="$5" 'BEGIN{printf "%.4e", n*s/t}')
  core=$(awk -v n="$3" -v s="$4" -v t="$5" -v p="$2" 'BEGIN{printf "%.4e", n*s/t/p}')
  RATE["$1/$2"]=$rate
  printf '%-16s %8s %7s %6s %10.3f %13s %13s\n' "$1" "$2" "$3" "$4" "$5" "$rate" "$core"
done
echo
for t in 1 2; do
  if [ -n "${RATE[liggghts/$t]:-}" ]; then
    awk -v a="${RATE[bed32k/$t]}" -v b="${RATE[liggghts/$t]}" -v t=$t \
      'BEGIN{printf "RATIO bed32k ours/LIGGGHTS at %d thread(s)/rank(s): %.2f\n", t, a/b}'
    [ -n "${RATE[bed32k_dimers/$t]:-}" ] && awk -v a="${RATE[bed32k_dimers/$t]}" -v b="${RATE[liggghts/$t]}" -v t=$t \
      'BEGIN{printf "RATIO dimers (ball-steps) ours / LIGGGHTS spheres at %d: %.2f\n", t, a/b}'
  fi
done
echo "# load after: $(cut -d' ' -f1-3 /proc/loadavg)"
