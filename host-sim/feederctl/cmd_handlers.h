/* cmd_handlers.h - the handlers of the command table (commands.h), one
 * group per file. Each check runs before the port opens and returns 0 or
 * EXIT_USAGE (one line printed); each run returns the exit status
 * (exit_status.h). A command whose check builds a request answered by
 * CommandAck / CommandReject runs fc_run_request (commands.h). Host only. */
#ifndef FEEDERCTL_CMD_HANDLERS_H
#define FEEDERCTL_CMD_HANDLERS_H

#include <stddef.h>
#include <stdint.h>

#include "host-sim/feederctl/commands.h"

/* cmd_drive.c: set, set-speed, set-amplitude, start, stop, clear-faults */
int drive_check_set(fc_call *c);
int drive_check_setpoint(fc_call *c);           /* the row's cmd: SetSpeed or SetAmplitude */
int drive_check_enable(fc_call *c);             /* Enable: the row's Run */
int drive_run_start(session *s, fc_call *c);    /* fc_run_request, then how the drive stays alive */
int drive_run_setpoint(session *s, fc_call *c); /* a refusal names the limit it broke */

/* cmd_status.c: status, scan */
int status_run(session *s, fc_call *c);
int scan_run(session *s, fc_call *c);

/* cmd_nodes.c: set-node (NodeAssign: a node id by serial) */
int nodes_check_set(fc_call *c);
int nodes_run_set(session *s, fc_call *c);

/* cmd_monitor.c: monitor */
int monitor_run(session *s, fc_call *c);

/* cmd_info.c: info, diag */
int info_run(session *s, fc_call *c);
int diag_run(session *s, fc_call *c);

/* cmd_param.c: get, set-param; save, reset-defaults, use-stored-coeffs, use-builtin-coeffs */
int param_check_get(fc_call *c);
int param_check_set(fc_call *c);
int param_run(session *s, fc_call *c); /* get, set-param: ParamValue */
int config_check(fc_call *c);          /* ConfigCommand: the row's action */

/* cmd_sweep.c: sweep */
int sweep_check(fc_call *c);
int sweep_run_cmd(session *s, fc_call *c);

/* cmd_commission.c: commission; cmd_calibrate.c: calibrate-speed */
int commission_check(fc_call *c);
int commission_run(session *s, fc_call *c);
int calibrate_check(fc_call *c);
int calibrate_run(session *s, fc_call *c);

/* cmd_coeffs.c: upload-coeffs */
int coeffs_check_upload(fc_call *c);
int coeffs_run_upload(session *s, fc_call *c);
/* NULL if b[0..n) is a coefficient set as far as the host can tell (size,
 * magic, version, CRCs), else what it is instead */
const char *coeffs_blob_problem(const uint8_t *b, size_t n);

/* cmd_transfer.c: upload, transfer-status, transfer-abort */
int transfer_check_upload(fc_call *c);
int transfer_run_upload(session *s, fc_call *c);
int transfer_check_control(fc_call *c); /* TransferControl: the row's op */
int transfer_run_control(session *s, fc_call *c);

/* cmd_flash.c: flash, rollback, boot-stay */
int flash_check(fc_call *c);
int flash_run(session *s, fc_call *c);
int boot_check(fc_call *c); /* BootCommand: the row's action */
int boot_run(session *s, fc_call *c);

/* cmd_recipe.c: recipe-save, recipe-list, recipe-show, recipe-select, recipe-delete */
int recipe_check_slot(fc_call *c); /* SLOT; the row's op */
int recipe_check_save(fc_call *c);
int recipe_run_request(session *s, fc_call *c); /* select, delete: acked, a refusal explained */
int recipe_run_save(session *s, fc_call *c);
int recipe_run_show(session *s, fc_call *c);
int recipe_run_list(session *s, fc_call *c);

/* cmd_backup.c: backup, restore */
int backup_check(fc_call *c);
int backup_run(session *s, fc_call *c);
int restore_check(fc_call *c); /* the whole file checked, before anything is sent */
int restore_run(session *s, fc_call *c);

#endif
