#!/bin/sh
# Size report for AVR images: flash (.text + .data) and RAM (.data + .bss + .noinit) in bytes and as
# a share of the MCU's capacity, and the free flash and RAM the board file's headroom keys ask for
# ([role] flash_headroom_bytes, ram_headroom_bytes; the limits come from the generated board.mk).
# Exits 1 if any image is over its limit, with one line on stderr naming the image, its size and the limit.
#
# usage: size-report.sh [-q] SIZE_TOOL MCU FLASH_BYTES SRAM_BYTES FLASH_LIMIT RAM_LIMIT ELF LABEL [...]
#   FLASH_LIMIT  the largest .text + .data that keeps the flash headroom below the bootloader
#   RAM_LIMIT    the most static RAM that keeps the RAM headroom
#   -q   print nothing for images within their limits (used right after linking each image)
set -eu

quiet=0
if [ "${1:-}" = "-q" ]; then quiet=1; shift; fi
[ $# -ge 8 ] || { echo "usage: $0 [-q] SIZE_TOOL MCU FLASH_BYTES SRAM_BYTES FLASH_LIMIT RAM_LIMIT ELF LABEL..." >&2; exit 2; }
size_tool=$1; shift 1

status=0
[ $quiet -eq 1 ] || printf '%-24s %-11s %8s %7s %8s %8s %7s %8s\n' image mcu "flash B" "of cap" "limit B" \
    "RAM B" "of cap" "limit B"
while [ $# -ge 7 ]; do
    mcu=$1; caps="$2 $3 $4 $5"; elf=$6; label=$7; shift 7
    sizes=$("$size_tool" -A "$elf" | awk '
        $1 == ".text" { text += $2 }
        $1 == ".data" { data += $2 }
        $1 == ".bss" || $1 == ".noinit" { bss += $2 }
        END { print text + data, data + bss }') || { echo "size-report: cannot read $elf" >&2; status=1; continue; }
    line=$(echo "$sizes $caps" | awk -v label="$label" -v mcu="$mcu" '{
        flash = $1; ram = $2; flash_cap = $3; ram_cap = $4; flash_limit = $5; ram_limit = $6
        printf "%-24s %-11s %8d %6.1f%% %8d %8d %6.1f%% %8d", label, mcu, flash, 100 * flash / flash_cap,
               flash_limit, ram, 100 * ram / ram_cap, ram_limit
        if (flash > flash_limit)
            printf "\nsize-report: %s: %d B of flash is over its limit of %d B (the board file'"'"'s flash_headroom_bytes below the bootloader)", label, flash, flash_limit
        if (ram > ram_limit)
            printf "\nsize-report: %s: %d B of static RAM is over its limit of %d B (the board file'"'"'s ram_headroom_bytes: %d B kept for the stack)", label, ram, ram_limit, ram_cap - ram_limit
        exit (flash > flash_limit || ram > ram_limit) }') && fits=1 || fits=0
    if [ $fits -eq 1 ]; then
        [ $quiet -eq 1 ] || echo "$line"
    else
        echo "$line" >&2
        status=1
    fi
done
exit $status
