#!/bin/sh
# Size report for AVR images: flash (.text + .data) and RAM (.data + .bss + .noinit) in bytes and as
# a share of the MCU's capacity (passed in from the generated board.mk, which takes it from the MCU
# data in harness/ledloc/board/mcus/). Exits 1 if any image does not fit.
#
# usage: size-report.sh [-q] SIZE_TOOL MCU FLASH_BYTES SRAM_BYTES ELF LABEL [MCU FLASH SRAM ELF LABEL ...]
#   -q   print nothing for images that fit (used right after linking each image)
set -eu

quiet=0
if [ "${1:-}" = "-q" ]; then quiet=1; shift; fi
[ $# -ge 6 ] || { echo "usage: $0 [-q] SIZE_TOOL MCU FLASH_BYTES SRAM_BYTES ELF LABEL..." >&2; exit 2; }
size_tool=$1; shift 1

status=0
[ $quiet -eq 1 ] || printf '%-24s %-11s %8s %7s %8s %7s\n' image mcu "flash B" "of cap" "RAM B" "of cap"
while [ $# -ge 5 ]; do
    mcu=$1; cap="$2 $3"; elf=$4; label=$5; shift 5
    sizes=$("$size_tool" -A "$elf" | awk '
        $1 == ".text" { text += $2 }
        $1 == ".data" { data += $2 }
        $1 == ".bss" || $1 == ".noinit" { bss += $2 }
        END { print text + data, data + bss }') || { echo "size-report: cannot read $elf" >&2; status=1; continue; }
    line=$(echo "$sizes $cap" | awk -v label="$label" -v mcu="$mcu" '{
        flash = $1; ram = $2; flash_cap = $3; ram_cap = $4
        over = (flash > flash_cap || ram > ram_cap)
        printf "%-24s %-11s %8d %6.1f%% %8d %6.1f%%%s\n", label, mcu, flash, 100 * flash / flash_cap,
               ram, 100 * ram / ram_cap, over ? "   DOES NOT FIT (" flash_cap " flash / " ram_cap " RAM)" : ""
        exit over }') && fits=1 || fits=0
    if [ $fits -eq 1 ]; then
        [ $quiet -eq 1 ] || echo "$line"
    else
        echo "$line" >&2
        status=1
    fi
done
exit $status
