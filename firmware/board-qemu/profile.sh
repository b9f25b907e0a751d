#!/usr/bin/env bash
# Where the firmware tick's instructions go: the self-test built with
# `--features trace` (ticks back to back) runs under QEMU with one
# instruction per translation block and every executed block logged; the
# program counters inside `firmware_tick` are counted and resolved through
# the debug info, inlined frames included. Prints instructions per tick:
# the total (the self-test's `instr_per_tick_mean`, within the few
# instructions of the meter), by function (inclusive: a function counts
# every instruction inlined into it) and by source line of this
# repository (the innermost such frame).
#
# Needs qemu-system-arm, llvm-objdump and llvm-symbolizer (Debian: `llvm`)
# and about a minute. `TOP=N` sets the rows of each table (default 30).
set -euo pipefail
cd "$(dirname "$0")"
TOP=${TOP:-30}
for tool in qemu-system-arm llvm-objdump llvm-symbolizer; do
  command -v "$tool" >/dev/null || { echo "profile: $tool is needed" >&2; exit 1; }
done
repo=$(cd ../.. && pwd)
cargo build --release --features trace
elf=target/thumbv7em-none-eabihf/release/board-qemu
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The tick's entry, and the return address of its one call (a 4-byte
# Thumb-2 `bl`): the counted window.
llvm-objdump -d --no-show-raw-insn "$elf" >"$work/dis"
entry=$(awk '/^[0-9a-f]+ <.*firmware_tick.*>:$/ {print $1; exit}' "$work/dis")
call=$(awk '/\tbl\t.*<.*firmware_tick.*>/ {sub(":", "", $1); print $1; exit}' "$work/dis")
[ -n "$entry" ] && [ -n "$call" ] || { echo "profile: firmware_tick not found in $elf" >&2; exit 1; }
ret=$(printf '%08x' $((16#$call + 4)))
entry=$(printf '%08x' $((16#$entry)))

echo "profile: tracing the self-test (entry $entry, return $ret)..." >&2
qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic \
  -semihosting-config enable=on,target=native -icount shift=0 \
  -singlestep -d exec,nochain -kernel "$elf" 2>&1 >"$work/out" |
  awk -F'[][/]' -v entry="$entry" -v ret="$ret" '
    /^Trace/ {
      pc = $3
      if (pc == entry) { inside = 1; ticks++ } else if (pc == ret) inside = 0
      if (inside) n[pc]++
    }
    END {
      print "# ticks", ticks
      for (pc in n) print pc, n[pc]
    }' >"$work/pcs"
grep -q "^trace ok" "$work/out" || { echo "profile: the traced run failed:" >&2; cat "$work/out" >&2; exit 1; }

ticks=$(awk '/^# ticks/ {print $3}' "$work/pcs")
grep -v '^#' "$work/pcs" >"$work/counts"
awk '{print "0x" $1}' "$work/counts" | llvm-symbolizer --inlining -C --obj="$elf" >"$work/frames"

# One paragraph of frames (function, file:line:col pairs) per address, in
# the order of the counts.
awk -v ticks="$ticks" -v repo="$repo/" -v top="$TOP" '
  function clean(f) {
    sub(/::h[0-9a-f]+$/, "", f)
    gsub(/\$u7b\$/, "{", f); gsub(/\$u7d\$/, "}", f)
    gsub(/\$LT\$/, "<", f); gsub(/\$GT\$/, ">", f); gsub(/\$u20\$/, " ", f)
    gsub(/\$C\$/, ",", f); gsub(/\$RF\$/, "\\&", f); gsub(/\.\./, "::", f)
    return f
  }
  function table(title, arr,   k, i, j, t, keys, m) {
    m = 0
    for (k in arr) keys[++m] = k
    for (i = 1; i <= m; i++)
      for (j = i + 1; j <= m; j++)
        if (arr[keys[j]] > arr[keys[i]]) { t = keys[i]; keys[i] = keys[j]; keys[j] = t }
    printf "\n%s (instructions per tick)\n", title
    for (i = 1; i <= m && i <= top; i++) printf "%9.1f  %s\n", arr[keys[i]] / ticks, keys[i]
  }
  NR == FNR { count[FNR] = $2; next }
  {
    n = count[FNR]; total += n
    delete seen
    line = ""
    for (i = 1; i < NF; i += 2) {
      f = clean($i)
      if (!(f in seen)) { seen[f] = 1; fn[f] += n }
      if (line == "" && index($(i + 1), repo) == 1) {
        loc = substr($(i + 1), length(repo) + 1); sub(/:[0-9]+$/, "", loc)
        line = loc "  " f
      }
    }
    if (line == "") line = "(outside this repository) " clean($(NF - 1))
    src[line] += n
  }
  END {
    printf "firmware tick: %.1f instructions per tick over %d ticks\n", total / ticks, ticks
    table("by function, inlined code included", fn)
    table("by source line", src)
  }' "$work/counts" RS= FS='\n' "$work/frames"
