/* Constant data in flash (avr-libc's pgmspace). Off the target (host-side unit tests of the pure
 * logic) the same names fall back to ordinary memory. */
#ifndef LEDLOC_PROGMEM_H
#define LEDLOC_PROGMEM_H

#if defined(__AVR__)
#include <avr/pgmspace.h>
/* PSTR literals in a mergeable-string section (ELF SHF_MERGE | SHF_STRINGS, "aMS"): the linker keeps
 * one copy of every string however many modules use it ("ARG" appears in 17 replies, " retries=" in 4)
 * and lets a string share the tail of a longer one. The section attribute cannot carry flags, so the
 * name closes the assembler's .section directive with its own flags and comments out (';', avr-as's
 * comment character) the ones gcc appends. The linker script places .progmem* in .text. */
#undef PSTR
#define PSTR(s)                                                                                        \
    (__extension__({                                                                                   \
        static const char __c[] __attribute__((section(".progmem.str,\"aMS\",@progbits,1;"))) = (s); \
        &__c[0];                                                                                       \
    }))
#else
#include <stdint.h>
#include <string.h>
#define PROGMEM
#define PSTR(s) (s)
#define pgm_read_byte(p) (*(const uint8_t *)(p))
#define memcpy_P memcpy
#define strcmp_P strcmp
#endif

#endif
