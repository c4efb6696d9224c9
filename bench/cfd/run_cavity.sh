#!/bin/bash
# Lid-driven cavity: ArmorFlow's bench_cavity next to OpenFOAM's simpleFoam (SIMPLEC + GAMG, the
# peer case /work/shared/peers/cfd/cavity1000/simple), one after the other in the same run, each
# pinned to the same core; prints wall times, iterations, errors against Ghia and the ratio.
#   2d: Re 1000, 129 x 129 (peer case as is)
#   3d: Re 100, 64^3 (the peer's 2D case turned into a cube: 64^3 cells, nu = 1e-2, walls on
#       front/back instead of empty; same schemes and fvSolution)
# usage: bench/cfd/run_cavity.sh [NREP=1]   env: BENCH=<path to bench_cavity>, CASES="2d 3d",
#        CPU=<core> (default 1), THREADS="1 2" (ArmorFlow OpenMP threads to run),
#        AF_ARGS_2D / AF_ARGS_3D (bench_cavity arguments of each case)
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
NREP=${1:-1}
CASES=${CASES:-"2d 3d"}
CPU=${CPU:-1}
THREADS=${THREADS:-"1 2"}
BENCH=${BENCH:-$HERE/../../build/bench/cfd/bench_cavity}
PEERS=${PEERS:-/work/shared/peers/cfd}
AF_ARGS_2D=${AF_ARGS_2D:-"--sweeps 8 --alpha 0.95 --tol 1e-7"}
AF_ARGS_3D=${AF_ARGS_3D:-"--sweeps 4 --alpha 0.95 --tol 1e-6"}
WORK=/tmp/af_bench_cavity
mkdir -p "$WORK"
OUT=$WORK/results_$(date -u +%Y%m%dT%H%M%SZ).txt
set +eu; source /usr/share/openfoam/etc/bashrc >/dev/null 2>&1; set -eu
[ -x "$BENCH" ] || { echo "bench_cavity not found at $BENCH (set BENCH=)"; exit 1; }
command -v simpleFoam >/dev/null || { echo "simpleFoam not found (dpkg -l openfoam)"; exit 1; }

echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2), loadavg $(cut -d' ' -f1-3 /proc/loadavg)" | tee "$OUT"

make_case() {  # make_case 2d|3d DIR
    rm -rf "$2"; cp -r "$PEERS/cavity1000/simple" "$2"
    rm -f "$2"/system/fvSolution.SIMPLE*
    if [ "$1" = 3d ]; then
        sed -i -e 's/^N .*/N   64;/' -e 's/^dz .*/dz  1;/' -e 's/(\$N \$N 1)/($N $N $N)/' \
               -e 's/type empty;/type wall;/' "$2/system/blockMeshDict"
        sed -i 's/frontAndBack { type empty; }/frontAndBack { type noSlip; }/' "$2/0/U"
        sed -i 's/frontAndBack { type empty; }/frontAndBack { type zeroGradient; }/' "$2/0/p"
        sed -i 's/^nu .*/nu              [0 2 -1 0 0 0 0] 1e-2;/' "$2/constant/transportProperties"
    fi
    (cd "$2" && blockMesh > log.blockMesh 2>&1)
}

for rep in $(seq 1 "$NREP"); do
for c in $CASES; do
    d=$WORK/foam_$c
    make_case "$c" "$d"
    cd "$d"
    t0=$(date +%s.%N)
    taskset -c "$CPU" simpleFoam > log.simpleFoam 2>&1
    t1=$(date +%s.%N)
    foam_wall=$(echo "$t1 - $t0" | bc)
    foam_it=$(grep -oP 'SIMPLE solution converged in \K[0-9]+' log.simpleFoam || grep -c '^Time = ' log.simpleFoam)
    foam_err="-"
    if [ "$c" = 2d ]; then
        last=$(foamListTimes -latestTime 2>/dev/null | tail -1)
        postProcess -func writeCellCentres -time "$last" > log.cc 2>&1
        foam_err=$(/usr/bin/python3 "$PEERS/common/compare_ghia.py" "$last" "$PEERS/common/ghia1982_re1000.csv" ghia \
                   | grep '^both' | grep -oP 'linear max\|err\|=\K[0-9.]+')
    fi
    echo "rep $rep $c simpleFoam: wall_s=$foam_wall iterations=$foam_it ghia_max=$foam_err" | tee -a "$OUT"
    for th in $THREADS; do
        if [ "$th" = 1 ]; then cpus=$CPU; else cpus=0-$(( $(nproc) - 1 )); fi
        if [ "$c" = 2d ]; then args=$AF_ARGS_2D; else args=$AF_ARGS_3D; fi
        line=$(OMP_NUM_THREADS=$th taskset -c "$cpus" "$BENCH" --case "$c" $args | grep '^RESULT')
        af_wall=$(echo "$line" | grep -oP 'wall_s=\K[0-9.]+')
        ratio=$(echo "scale=3; $af_wall / $foam_wall" | bc)
        echo "rep $rep $c armorflow threads=$th: $line" | tee -a "$OUT"
        echo "rep $rep $c ratio armorflow(threads=$th)/simpleFoam = $ratio" | tee -a "$OUT"
    done
done
done
echo "results in $OUT"
