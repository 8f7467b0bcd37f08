/*
 * ledloc_tags.c — the .mmcu tags of the ledloc bench, for firmware built outside this project.
 *
 * Drop this file into your AVR build (plain avr-gcc, a Makefile, arduino-mk) to have the bench check
 * the image against the board file instead of assuming (docs/own-firmware.md, "Tags"):
 *
 *   compile  -mmcu=atmega328p -DF_CPU=16000000UL -DLEDLOC_REVISION='"rev-a"' -DLEDLOC_ROLE='"scanner"'
 *   link     -Wl,--undefined=_mmcu,--section-start=.mmcu=0x910000
 *
 * --undefined=_mmcu keeps the record through --gc-sections (nothing references it), `used` keeps it
 * through -flto; --section-start puts the section where no MCU memory is (0x910000, simavr's
 * convention): left at the default the linker places it among .data and the image runs with
 * corrupted data, which the bench refuses. Convert to HEX with avr-objcopy -j .text -j .data so the
 * tags stay out of the flash image.
 *
 * Every record is tag, length, payload (no padding): simavr's MCU name (tag 1, 64-byte string) and
 * F_CPU (tag 2, 32-bit little-endian), ledloc's board revision (0xA0) and role (0xA1), 64-byte
 * NUL-padded strings. LEDLOC_REVISION is optional (the revision is then not checked).
 */
#include <stdint.h>

#ifndef F_CPU
#error "ledloc_tags.c: define F_CPU (e.g. -DF_CPU=16000000UL)"
#endif
#ifndef LEDLOC_ROLE
#error "ledloc_tags.c: define LEDLOC_ROLE as \"scanner\" or \"robot\""
#endif
#ifndef LEDLOC_REVISION
#define LEDLOC_REVISION ""
#endif

#define LEDLOC_TAGS_STR2(x) #x
#define LEDLOC_TAGS_STR(x) LEDLOC_TAGS_STR2(x)

struct ledloc_tag_string {
	uint8_t tag, len;
	char text[64];
} __attribute__((packed));

struct ledloc_tag_long {
	uint8_t tag, len;
	uint32_t value;
} __attribute__((packed));

/* One object, so that keeping the symbol _mmcu keeps every record. */
const struct {
	struct ledloc_tag_string mcu;
	struct ledloc_tag_long f_cpu;
	struct ledloc_tag_string revision;
	struct ledloc_tag_string role;
} __attribute__((packed)) _mmcu __attribute__((section(".mmcu"), used)) = {
	.mcu = {0x01, 64, LEDLOC_TAGS_STR(__AVR_DEVICE_NAME__)},
	.f_cpu = {0x02, 4, F_CPU},
	.revision = {0xA0, 64, LEDLOC_REVISION},
	.role = {0xA1, 64, LEDLOC_ROLE},
};
