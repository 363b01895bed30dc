/* back_edge.c - a planted link back-edge (README): compiled as if it were
 * firmware/tick/back_edge.c, it calls up into firmware/app/supervisor. */
#include <stdbool.h>
#include <stdint.h>

void sup_set_flag(uint16_t flag, bool on);
void tick_planted_back_edge(void);

void tick_planted_back_edge(void)
{
    sup_set_flag(1u, true);
}
