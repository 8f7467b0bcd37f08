# The robot example sketch on an Arduino Nano (examples/arduino/arduino.mk).
LEDLOC_ROLE = robot
BOARD_TAG = nano
BOARD_SUB = atmega328
ARDUINO_LIBS = SPI
include ../arduino.mk
