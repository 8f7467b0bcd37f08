# examples/arduino/arduino.mk — what every example sketch's Makefile shares: Debian's arduino-mk
# (apt: arduino-core-avr arduino-mk) for an Arduino UNO / Nano (ATmega328P, 16 MHz), the ledloc
# tags (examples/ledloc_tags.c, linked in through each sketch folder's ledloc_tags.c symlink), and
# the fix Debian's arduino-core-avr 1.8.7 needs with Debian's gcc-avr 5.4 (WString.cpp uses
# DECIMAL_DIG, which that compiler's <float.h> only has as __DECIMAL_DIG__).
#
#   make -C examples/arduino/ledloc_scanner OBJDIR=$PWD/build/arduino/ledloc_scanner
#
# A sketch sets LEDLOC_ROLE (scanner or robot), BOARD_TAG (uno, nano) and ARDUINO_LIBS, then
# includes this file. arduino-mk does not generate function prototypes as the Arduino IDE does:
# the sketches define every function before its first use.
ARDUINO_DIR ?= /usr/share/arduino
ARDMK_DIR ?= /usr/share/arduino
AVR_TOOLS_DIR ?= /usr
LEDLOC_REVISION ?= rev-a
OBJDIR ?= $(CURDIR)/../../../build/arduino/$(notdir $(CURDIR))

CPPFLAGS += -DDECIMAL_DIG=__DECIMAL_DIG__
CPPFLAGS += -DLEDLOC_ROLE='"$(LEDLOC_ROLE)"' -DLEDLOC_REVISION='"$(LEDLOC_REVISION)"'
# The tags survive --gc-sections and -flto only with _mmcu kept, and sit outside the MCU's memory.
LDFLAGS += -Wl,--undefined=_mmcu,--section-start=.mmcu=0x910000

include $(ARDMK_DIR)/Arduino.mk
