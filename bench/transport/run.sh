#!/bin/bash
# Runs bench_exchange (built beforehand; this script builds nothing) and then the peer pyzmq
# benchmark (shared/peers/transport/bench_transport.py, copied to /tmp as its README asks) in one
# go, so both see the same machine load, and prints the ratios. About 2.5 minutes on 2 cores.
#
# usage: bench/transport/run.sh [BUILD_DIR]      (default /work/main/build-bench)
# env:   CPU_MAIN=1 CPU_PEER=0   cores for the main and the peer process (-1: no pinning), as the
#                                peer's run.sh pins them
#        PEER_SIZES=1048576      PUSH/PULL sizes of the peer run; 67108864 (64 MiB) adds ~90 s on
#                                this VM (2 GiB per measurement at ~0.15-0.4 GB/s, 3 times, 2
#                                transports), the peer's full list is 65536,1048576,8388608,67108864
#        SKIP_PEER=1             only bench_exchange
#        ARMORFLOW_SHARED_DIR    folder holding peers/ (default: ../shared next to the repo)
# Output (markdown tables, JSON) goes to a fresh /tmp/armorflow-transport-* folder, named at the end.
set -euo pipefail
HERE=$(cd "$(dirname "$0")" && pwd)
BUILD=${1:-/work/main/build-bench}
BIN=$BUILD/bench/transport/bench_exchange
CPU_MAIN=${CPU_MAIN:-1}
CPU_PEER=${CPU_PEER:-0}
PEER_SIZES=${PEER_SIZES:-1048576}
SHARED=${ARMORFLOW_SHARED_DIR:-$(cd "$HERE/../../.." && pwd)/shared}
if [ ! -x "$BIN" ]; then
  echo "error: $BIN does not exist; build it first:" >&2
  echo "  cmake --build $BUILD -j2 --target bench_exchange" >&2
  exit 2
fi
OUT=$(mktemp -d /tmp/armorflow-transport-XXXXXX)

echo "# Transport benchmark $(date -u +%FT%TZ)"
echo "machine: $(lscpu | sed -n 's/^Model name: *//p'), $(nproc) cores; loadavg at start: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "command: $0 $BUILD  (CPU_MAIN=$CPU_MAIN CPU_PEER=$CPU_PEER PEER_SIZES=$PEER_SIZES)"
echo

echo "## 1/3 bench_exchange (malloc keep: freed memory is reused)"
"$BIN" --cpu-main "$CPU_MAIN" --cpu-peer "$CPU_PEER" --json "$OUT/keep.json" | tee "$OUT/keep.md"
echo

echo "## 2/3 bench_exchange --malloc default (glibc as the services run today), small sizes, tcp"
"$BIN" --cpu-main "$CPU_MAIN" --cpu-peer "$CPU_PEER" --malloc default --sizes 1000,10000 \
  --transports tcp --sections exchange --reps-scale 0.2 --json "$OUT/default.json" |
  tee "$OUT/default.md"
echo

if [ "${SKIP_PEER:-0}" != 1 ]; then
  echo "## 3/3 peer: shared/peers/transport/bench_transport.py (pyzmq, numpy, python protobuf)"
  if ! /usr/bin/python3 -c 'import zmq, numpy, google.protobuf' 2>/dev/null; then
    echo "error: the peer needs python3-zmq, python3-numpy and python3-protobuf:" >&2
    echo "  apt-get install -y python3-zmq python3-numpy python3-protobuf" >&2
    exit 3
  fi
  cp -r "$SHARED/peers/transport" "$OUT/peer"
  chmod -R u+w "$OUT/peer"
  unset BENCH_QUICK
  (cd "$OUT/peer" && /usr/bin/python3 ./bench_transport.py --cpu-main "$CPU_MAIN" \
    --cpu-peer "$CPU_PEER" --sizes "$PEER_SIZES" --json "$OUT/peer.json" >"$OUT/peer.log")
  /usr/bin/python3 "$OUT/peer/format_results.py" "$OUT/peer.json" | tee "$OUT/peer.md"
  echo
fi

echo "## Ratios (same run; < 1 means ArmorFlow is faster or smaller)"
/usr/bin/python3 - "$OUT" <<'EOF'
import json, os, sys
out = sys.argv[1]
K = json.load(open(os.path.join(out, 'keep.json')))
D = json.load(open(os.path.join(out, 'default.json')))
P = json.load(open(os.path.join(out, 'peer.json'))) if os.path.exists(os.path.join(out, 'peer.json')) else None
rows = []
def row(what, a, b, note=''):
    if a is None or b is None or b == 0:
        return
    rows.append('| %s | %.4g | %.4g | %.2f | %s |' % (what, a, b, a / b, note))
for n in (1000, 10000):
    k, d = K.get('exchange_wire_ms_tcp_%d' % n), D.get('exchange_wire_ms_tcp_%d' % n)
    row('exchange tcp %g particles, ms: glibc default / malloc keep' % n, d, k,
        'first-touch page faults of fresh buffers')
for tr in ('tcp', 'ipc'):
    for n in (1000, 10000, 100000, 1000000):
        w, r = K.get('exchange_wire_ms_%s_%d' % (tr, n)), K.get('exchange_raw_ms_%s_%d' % (tr, n))
        row('exchange %s %g particles, ms: wire / raw ZeroMQ floor' % (tr, n), w, r)
if P:
    for tr in ('tcp', 'ipc'):
        py = P['latency'][tr]['median_us']
        row('%s empty round trip, us: wire Heartbeat / pyzmq REQ/REP 64 B' % tr,
            K.get('heartbeat_rtt_us_' + tr), py)
        row('%s empty round trip, us: C++ raw DEALER 64 B / pyzmq REQ/REP 64 B' % tr,
            K.get('raw64_rtt_us_' + tr), py)
        for size in P['throughput'][tr]:
            s = int(size)
            lab = '%d KiB' % (s >> 10) if s < (1 << 20) else '%d MiB' % (s >> 20)
            py_gbps = P['throughput'][tr][size]['GBps_median']
            b, w = K.get('exchange_bytes_%s_1000000' % tr), K.get('exchange_wire_ms_%s_1000000' % tr)
            if b and w:
                row('%s GB/s: wire exchange 1e6 (264 MB round trip) / pyzmq PUSH/PULL %s one-way'
                    % (tr, lab), b / w / 1e6, py_gbps, 'round trip incl. codec vs one-way stream')
    row('memcpy 64 MiB GB/s: C++ / numpy copyto', K.get('memcpy_64MiB_GBps'), P['memcpy']['GBps_median'])
    row('first-touch fill 64 MiB GB/s: C++ mmap+memset / numpy fresh fill',
        K.get('first_touch_64MiB_GBps'), P['memcpy']['first_touch_fill_GBps_median'])
    pb = P['protobuf']['default']
    row('packed repeated double 1e6 serialize GB/s: C++ / python protobuf [%s]' % pb['backend'],
        K.get('packed_encode_GBps'), pb['repeated_double']['serialize_GBps'])
    row('packed repeated double 1e6 parse GB/s: C++ / python protobuf [%s]' % pb['backend'],
        K.get('packed_decode_GBps'), pb['repeated_double']['parse_GBps'])
row('1e6 doubles ms: packed encode+decode / raw frame encode+decode',
    K['packed_encode_ms'] + K['packed_decode_ms'], K['raw_encode_ms'] + K['raw_decode_ms'])
row('[1e6,3] frame decode ms: as wire::decode (2 copies) / one copy',
    K['vec3_decode_two_copies_ms'], K['vec3_decode_one_copy_ms'])
print('| ratio | a | b | a / b | note |\n|---|---|---|---|---|')
print('\n'.join(rows))
EOF
echo
echo "results: $OUT"
