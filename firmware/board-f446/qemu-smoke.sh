#!/usr/bin/env bash
# QEMU smoke test of the board-f446 application: the `qemu` build (same
# app for QEMU's netduinoplus2, an STM32F405) on an emulated USART6, the
# real `mmt-host` on the other end of a pty. Passes when the host reports
# the master's HelloAck (a session) and MasterToHost frames arriving with
# no bad frame and no sequence gap (at least 4 after the HelloAck: the rate
# depends on the machine's load, see the README). Prints one line:
#   qemu smoke ok: session=1 master_in=N in S s (R frames/s) bad=0 lost=0
# What this does not prove: README.md, "QEMU smoke test".
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
secs="${SMOKE_SECONDS:-3}"

(cd "$root" && cargo build --release -q -p host)
# Shares target/ with the F446 build (common dependencies compile once);
# the ELF there is the QEMU image until the next F446 build.
(cd "$here" && cargo build --release -q --no-default-features --features qemu)
elf="$here/target/thumbv7em-none-eabihf/release/board-f446"
host="$root/target/release/mmt-host"

work="$(mktemp -d)"
qemu_pid=""
cleanup() {
  if [ -n "$qemu_pid" ]; then kill "$qemu_pid" 2>/dev/null || true; fi
  rm -rf "$work"
}
trap cleanup EXIT

# serial0..5 are USART1, USART2, USART3, UART4, UART5, USART6. USART6 is
# the host link; USART2, unused by the firmware, stands in for the slave
# board's port (mmt-host needs one; it just never answers).
timeout $((secs + 30)) qemu-system-arm -machine netduinoplus2 -nographic -monitor none \
  -kernel "$elf" -serial null -serial pty -serial null -serial null -serial null -serial pty \
  >"$work/qemu.out" 2>&1 &
qemu_pid=$!
pty() { sed -n "s|.*\(/dev/pts/[0-9]*\) (label $1).*|\1|p" "$work/qemu.out"; }
for _ in $(seq 50); do
  [ -n "$(pty serial5)" ] && [ -n "$(pty serial1)" ] && break
  sleep 0.1
done
master="$(pty serial5)"
slave="$(pty serial1)"
if [ -z "$master" ] || [ -z "$slave" ]; then
  echo "qemu smoke FAILED: QEMU gave no ptys:" >&2
  cat "$work/qemu.out" >&2
  exit 1
fi

timeout $((secs + 20)) "$host" --master "$master" --slave "$slave" --baud 921600 \
  --duration "$secs" 2>"$work/host.err" || {
  echo "qemu smoke FAILED: mmt-host exited with an error:" >&2
  cat "$work/host.err" >&2
  exit 1
}
summary="$(grep '^mmt-host: summary ' "$work/host.err" || true)"
val() { echo "$summary" | tr ' ' '\n' | sed -n "s/^$1=//p"; }
sessions="$(val master_sessions)"
frames="$(val master_in)"
bad="$(val master_bad)"
lost="$(val master_lost)"
elapsed="$(val elapsed_s)"
if [ -z "$summary" ] || [ "${sessions:-0}" -lt 1 ] || [ "${frames:-0}" -lt 5 ] \
  || [ "$bad" != 0 ] || [ "$lost" != 0 ]; then
  echo "qemu smoke FAILED: no session or no clean MasterToHost stream:" >&2
  cat "$work/host.err" >&2
  exit 1
fi
rate="$(awk -v n="$frames" -v t="$elapsed" 'BEGIN { printf "%.0f", n / t }')"
echo "qemu smoke ok: session=$sessions master_in=$frames in $elapsed s ($rate frames/s) bad=$bad lost=$lost"
