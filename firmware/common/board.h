/*
 * The board description for the image being compiled: the header generated from
 * fixtures/boards/<rev>.toml by `python -m ledloc.board.headers` (never edit it; the build verifies it).
 * The Makefile defines LEDLOC_ROLE_SCANNER or LEDLOC_ROLE_ROBOT and puts the generated directory on
 * the include path, and force-includes this file into every translation unit (-include board.h),
 * so F_CPU is defined before any avr-libc header (<util/delay.h>) whatever a file's include order.
 *
 * (The generated headers share one include guard, LEDLOC_BOARD_H: a translation unit sees exactly
 * one role's board; this wrapper's guard must differ from it.)
 */
#ifndef LEDLOC_COMMON_BOARD_H
#define LEDLOC_COMMON_BOARD_H

#include "gpio.h" /* the header's pins are GPIO_Pxn constants */

#if defined(LEDLOC_ROLE_SCANNER) && !defined(LEDLOC_ROLE_ROBOT)
#include "board_scanner.h"
#if !defined(BOARD_ROLE_SCANNER) || defined(BOARD_ROLE_ROBOT)
#error "board_scanner.h does not describe the scanner role"
#endif
#elif defined(LEDLOC_ROLE_ROBOT) && !defined(LEDLOC_ROLE_SCANNER)
#include "board_robot.h"
#if !defined(BOARD_ROLE_ROBOT) || defined(BOARD_ROLE_SCANNER)
#error "board_robot.h does not describe the robot role"
#endif
#else
#error "compile with exactly one of -DLEDLOC_ROLE_SCANNER / -DLEDLOC_ROLE_ROBOT (the Makefile does)"
#endif

#if !defined(F_CPU) || !defined(BOARD_F_CPU_HZ) || !defined(BOARD_MCU) || !defined(BOARD_REVISION) \
    || !defined(BOARD_VCC_MV)
#error "generated board header lacks F_CPU, BOARD_F_CPU_HZ, BOARD_MCU, BOARD_REVISION or BOARD_VCC_MV"
#endif
_Static_assert(F_CPU == BOARD_F_CPU_HZ, "F_CPU and BOARD_F_CPU_HZ disagree");

#endif
