#!/usr/bin/env bash
# Host-side setup for docker/compose.yaml: two virtual SocketCAN interfaces.
#   vcan0  vehicle bus (500 kbit/s on a real car; vcan has no bitrate)
#   vcan1  plant I/O bus
# Needs root and a kernel with the vcan module. Idempotent.
set -euo pipefail
modprobe vcan
for dev in vcan0 vcan1; do
  if ! ip link show "$dev" >/dev/null 2>&1; then
    ip link add dev "$dev" type vcan
  fi
  ip link set up "$dev"
done
ip -details link show type vcan
