/* twin_feeder.h - the fixture of test_twin_feeder's scenarios: the
 * shipped image on the twin's board, the booted board they share (its
 * snapshot), the commands and waits they use, the coverage they add up.
 * Each group of scenarios in its own file (feeder_<group>.c), run by
 * test_twin_feeder.c. */
#ifndef TWIN_FEEDER_H
#define TWIN_FEEDER_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "firmware/store/config.h"
#include "firmware/base/status.h"
#include "hal/hal_board.h"
#include "hal/hal_image.h"
#include "tests/twin/twin_host.h"

#define HEX            "build/stm32f405-feeder/flash-all.hex"
#define V101_B         "build/twin-v101/feeder-b.bin"
#define SLOT_A_VECTORS 0x08020200u

/* The booted board (restored from its snapshot after the first call);
 * done() adds a board's coverage and frees it unless it is that one. */
th *boot(void);
void done(th *h);
/* The board's coverage so far, written as the coverage report reads it
 * (TWIN_COVERAGE, default build/host/tests/twin/coverage.txt); the shared
 * board freed. */
void feeder_finish(void);

/* The next Heartbeat's fault word, -1 without one. */
int32_t heartbeat_faults(th *h);
void set_drive(th *h, unsigned dv, unsigned chz);
int enable(th *h, unsigned run, bool clear);
int set_param(th *h, uint8_t index, int32_t value);
/* A Heartbeat from node (the bootloader's if state_is_boot) within s. */
bool heartbeat_from(th *h, unsigned node, unsigned state_is_boot, double within);
bool app_started(th *h, double within);
/* A file's bytes (a static buffer of the flash's size). */
uint8_t *read_file(const char *path, uint32_t *len);
bool slot(th *h, unsigned page, proto_info *info);
/* The address of the first function of an ELF file whose name starts
 * with prefix (the symbol table's STT_FUNC), Thumb bit clear; 0 if none. */
uint32_t elf_function(const char *path, const char *prefix);

/* The groups (feeder_<group>.c). */
extern const struct CMUnitTest twin_feeder_drive[];
extern const size_t twin_feeder_drive_count;
extern const struct CMUnitTest twin_feeder_store[];
extern const size_t twin_feeder_store_count;
extern const struct CMUnitTest twin_feeder_faults[];
extern const size_t twin_feeder_faults_count;
extern const struct CMUnitTest twin_feeder_io[];
extern const size_t twin_feeder_io_count;

#endif
