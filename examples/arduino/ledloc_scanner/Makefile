# The scanner example sketch on an Arduino UNO (examples/arduino/arduino.mk).
LEDLOC_ROLE = scanner
BOARD_TAG = uno
ARDUINO_LIBS =
include ../arduino.mk
