/*
 * mmcu_tags.c — read the .mmcu section of an AVR ELF: simavr's tags (MCU name, F_CPU) and ledloc's
 * (board revision, role, firmware version), so a bench refuses an image built for another board
 * before simavr ever runs it. The record layout is described in firmware/common/ledloc_mmcu_tags.h
 * and docs/own-firmware.md. An ELF without the section, or without some of the tags, is read as
 * such (board.c takes what is missing from the board file); a section linked anywhere but
 * LEDLOC_MMCU_SECTION_ADDR is refused: there the linker gives it memory the MCU uses (it lands in RAM
 * after .data, or in flash between .text and .data's load image, which then no longer follows .text
 * where simavr and the start-up code expect it), and the image runs with corrupted data.
 */
#include <fcntl.h>
#include <gelf.h>
#include <libelf.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "avr/avr_mcu_section.h"
#include "ledloc_mmcu_tags.h"
#include "bench_internal.h"

/* simavr's 32-bit records (F_CPU) are little-endian, len 4. */
static uint32_t find_long(const uint8_t *p, size_t size, uint8_t tag)
{
	for (size_t pos = 0; pos + 2 <= size && pos + 2 + p[pos + 1] <= size; pos += 2 + p[pos + 1])
		if (p[pos] == tag && p[pos + 1] >= 4)
			return (uint32_t)p[pos + 2] | (uint32_t)p[pos + 3] << 8 | (uint32_t)p[pos + 4] << 16 |
			       (uint32_t)p[pos + 5] << 24;
	return 0;
}

static void parse_tags(const uint8_t *p, size_t size, lle_mmcu_info_t *info)
{
	ledloc_mmcu_find_string(p, size, AVR_MMCU_TAG_NAME, info->mcu, sizeof(info->mcu));
	ledloc_mmcu_find_string(p, size, LEDLOC_MMCU_TAG_BOARD, info->revision, sizeof(info->revision));
	ledloc_mmcu_find_string(p, size, LEDLOC_MMCU_TAG_ROLE, info->role, sizeof(info->role));
	ledloc_mmcu_find_string(p, size, LEDLOC_MMCU_TAG_FW_VERSION, info->firmware, sizeof(info->firmware));
	info->f_cpu = find_long(p, size, AVR_MMCU_TAG_FREQUENCY);
}

int lle_mmcu_read(const char *elf_path, lle_mmcu_info_t *info, char *err, size_t err_len)
{
	memset(info, 0, sizeof(*info));
	if (elf_version(EV_CURRENT) == EV_NONE) {
		snprintf(err, err_len, "libelf is unusable");
		return -1;
	}
	int fd = open(elf_path, O_RDONLY);
	if (fd < 0) {
		snprintf(err, err_len, "cannot open ELF %s", elf_path);
		return -1;
	}
	int rc = -1;
	Elf *elf = elf_begin(fd, ELF_C_READ, NULL);
	GElf_Ehdr ehdr;
	size_t shstrndx;
	if (!elf || elf_kind(elf) != ELF_K_ELF || !gelf_getehdr(elf, &ehdr)) {
		snprintf(err, err_len, "%s is not an ELF file", elf_path);
		goto out;
	}
	if (ehdr.e_machine != EM_AVR) {
		snprintf(err, err_len, "%s is not an AVR ELF (machine %u)", elf_path, ehdr.e_machine);
		goto out;
	}
	if (elf_getshdrstrndx(elf, &shstrndx) != 0) {
		snprintf(err, err_len, "%s has no section name table", elf_path);
		goto out;
	}
	for (Elf_Scn *scn = NULL; (scn = elf_nextscn(elf, scn));) {
		GElf_Shdr shdr;
		const char *name;
		if (!gelf_getshdr(scn, &shdr) || !(name = elf_strptr(elf, shstrndx, shdr.sh_name)))
			continue;
		if (strcmp(name, LEDLOC_MMCU_SECTION_NAME) != 0)
			continue;
		if (shdr.sh_addr != LEDLOC_MMCU_SECTION_ADDR) {
			snprintf(err, err_len,
			         "%s has its .mmcu section at 0x%06llx, inside the MCU's memory, where it corrupts .data: "
			         "link with -Wl,--section-start=.mmcu=0x%06lx (docs/own-firmware.md)",
			         elf_path, (unsigned long long)shdr.sh_addr, LEDLOC_MMCU_SECTION_ADDR);
			goto out;
		}
		info->has_section = true;
		Elf_Data *data = elf_getdata(scn, NULL);
		if (data && data->d_buf)
			parse_tags(data->d_buf, data->d_size, info);
		break;
	}
	rc = 0;
out:
	if (elf)
		elf_end(elf);
	close(fd);
	return rc;
}
