/* transfer_gate.c - the application's transfer_may_write (transfer.h):
 * the block transfer's sinks erase and program flash, which blocks and
 * needs the outputs off: only while the drive is IDLE. Apart from
 * transfer.c so that the transfer links without the application (the
 * bootloader provides its own). */
#include "firmware/app/supervisor.h"
#include "firmware/proto/transfer.h"

bool transfer_may_write(void)
{
    sup_status s;
    sup_get_status(&s);
    return s.state == SUP_IDLE;
}
