/* The scanner's host commands (docs/host-protocol.md). */
#ifndef LEDLOC_SCANNER_COMMANDS_H
#define LEDLOC_SCANNER_COMMANDS_H

void scanner_commands_init(void);
/* Handle every received byte; runs the commands of the complete lines. Never blocks on input. */
void scanner_commands_service(void);

#endif
