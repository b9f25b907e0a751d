#!/usr/bin/env bash
# Flash and static RAM of the release image, from its ELF sections:
# flash = everything placed in flash (vector table, .text, .rodata) plus
# the initial values of .data; RAM = .data + .bss + .uninit (the stack
# comes on top). Fails above the design targets (64 KiB, 16 KiB).
set -euo pipefail
elf="${1:-$(dirname "$0")/target/thumbv7em-none-eabihf/release/board-f446}"
size -A "$elf" | awk '
  $3 >= 134217728 && $3 < 134217728 + 524288 { flash += $2 }
  $3 >= 536870912 && $3 < 536870912 + 131072 { ram += $2; if ($1 == ".data") flash += $2 }
  END {
    printf "board-f446 flash_bytes=%d (target <= 65536) ram_bytes=%d (target <= 16384, stack not included)\n", flash, ram
    if (flash > 65536 || ram > 16384) { print "board-f446: over the size target"; exit 1 }
  }'
