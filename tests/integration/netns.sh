#!/usr/bin/env bash
# Two network namespaces joined by a veth pair, for the network test:
#   netns.sh up TAG SUBNET   -> af-a-TAG (SUBNET.1/30) <-veth-> af-b-TAG (SUBNET.2/30)
#   netns.sh down TAG
# SUBNET is the first three octets (e.g. 10.231.17). Needs root and iproute2.
set -euo pipefail
cmd=$1 tag=$2
a=af-a-$tag b=af-b-$tag
case $cmd in
  up)
    net=$3
    ip netns add "$a"
    ip netns add "$b"
    ip link add "va$tag" type veth peer name "vb$tag"
    ip link set "va$tag" netns "$a"
    ip link set "vb$tag" netns "$b"
    ip -n "$a" addr add "$net.1/30" dev "va$tag"
    ip -n "$b" addr add "$net.2/30" dev "vb$tag"
    for n in "$a" "$b"; do ip -n "$n" link set lo up; done
    ip -n "$a" link set "va$tag" up
    ip -n "$b" link set "vb$tag" up
    ;;
  down)
    ip netns del "$a" 2>/dev/null || true
    ip netns del "$b" 2>/dev/null || true
    ;;
esac
