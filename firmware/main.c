/* main.c - the boards' entry (host-sim has its own). */
#include "hal/hal_board.h"
#include "firmware/app.h"

int main(void)
{
    hal_board_init();
    app_init();
    for (;;) {
        app_poll();
        hal_board_idle(); /* until the next interrupt: a tick, a frame */
    }
}
