/* twin_snapshot.c - the whole twin's state saved and put back: the CPU's
 * registers (Unicorn's context save), the memories (flash, OTP, SRAM,
 * CCM) and the chip's models (twin_mcu, every model's state by value),
 * with the engine's own state (statistics, pending interrupt, the tick
 * being timed). A run from a restored snapshot is the run from the moment
 * it was taken: the same instructions, the same virtual time, the same
 * registers (test_twin_feeder checks it).
 *
 * What a snapshot does not hold: the coverage (the union of everything
 * this engine executed: it only grows), the code Unicorn and the decoder
 * translated (kept, except for the flash that differs from the snapshot's,
 * which is dropped), the service and the log (the caller's), the pacing
 * (re-based on the wall clock at the restore). */
#include <stdlib.h>
#include <string.h>

#include "host-sim/twin/twin_engine.h"

struct twin_snapshot {
    const twin *owner;
    uc_context *ctx;
    struct twin engine; /* the engine's and the chip's state by value */
    uint8_t *flash, *otp, *sram, *ccm;
};

static uint8_t *copy_of(const uint8_t *p, size_t n)
{
    uint8_t *q = malloc(n);
    if (q) {
        memcpy(q, p, n);
    }
    return q;
}

twin_snapshot *twin_snapshot_save(twin *t)
{
    twin_apply_fixups(t);
    twin_snapshot *s = calloc(1, sizeof *s);
    if (!s) {
        return NULL;
    }
    const twin_mcu *m = &t->m;
    s->owner = t;
    s->engine = *t;
    s->flash = copy_of(m->flash, TWIN_FLASH_SIZE);
    s->otp = copy_of(m->otp, TWIN_OTP_PAGE_SIZE);
    s->sram = copy_of(m->sram, TWIN_SRAM_SIZE);
    s->ccm = copy_of(m->ccm, TWIN_CCM_SIZE);
    if (!s->flash || !s->otp || !s->sram || !s->ccm || uc_context_alloc(t->uc, &s->ctx) != UC_ERR_OK ||
        uc_context_save(t->uc, s->ctx) != UC_ERR_OK) {
        twin_snapshot_free(s);
        return NULL;
    }
    return s;
}

void twin_snapshot_free(twin_snapshot *s)
{
    if (!s) {
        return;
    }
    if (s->ctx) {
        uc_context_free(s->ctx);
    }
    free(s->flash);
    free(s->otp);
    free(s->sram);
    free(s->ccm);
    free(s);
}

/* The flash offsets [*lo, *hi) where a and b differ; false if nowhere. */
static bool differ(const uint8_t *a, const uint8_t *b, uint32_t n, uint32_t *lo, uint32_t *hi)
{
    enum { CHUNK = 4096 };
    bool any = false;
    for (uint32_t o = 0; o < n; o += CHUNK) {
        if (memcmp(a + o, b + o, CHUNK) != 0) {
            if (!any) {
                *lo = o;
            }
            *hi = o + CHUNK;
            any = true;
        }
    }
    return any;
}

int twin_snapshot_restore(twin *t, const twin_snapshot *s)
{
    if (!s || s->owner != t) {
        return -1;
    }
    twin_apply_fixups(t);
    twin_mcu *m = &t->m;
    /* the code translated from flash that is about to change, and from
     * the ranges either state had written since its last drop */
    uint32_t lo = TWIN_FLASH_SIZE, hi = 0, dlo, dhi;
    if (differ(m->flash, s->flash, TWIN_FLASH_SIZE, &dlo, &dhi)) {
        lo = dlo;
        hi = dhi;
    }
    const twin_flashif *fs[2] = {&m->fl, &s->engine.m.fl};
    for (int i = 0; i < 2; i++) {
        if (fs[i]->dirty_hi > fs[i]->dirty_lo) {
            lo = fs[i]->dirty_lo < lo ? fs[i]->dirty_lo : lo;
            hi = fs[i]->dirty_hi > hi ? fs[i]->dirty_hi : hi;
        }
    }
    if (hi > lo) {
        twin_drop_code(t, lo, hi);
    }
    memcpy(m->flash, s->flash, TWIN_FLASH_SIZE);
    memcpy(m->otp, s->otp, TWIN_OTP_PAGE_SIZE);
    memcpy(m->sram, s->sram, TWIN_SRAM_SIZE);
    memcpy(m->ccm, s->ccm, TWIN_CCM_SIZE);

    /* the state by value; what belongs to this engine and its caller stays */
    struct twin keep = *t;
    *t = s->engine;
    t->uc = keep.uc;
    t->cs = keep.cs;
    t->cache = keep.cache;
    t->cover = keep.cover;
    t->service = keep.service;
    t->service_ctx = keep.service_ctx;
    t->service_period = keep.service_period;
    t->m.flash = keep.m.flash;
    t->m.otp = keep.m.otp;
    t->m.sram = keep.m.sram;
    t->m.ccm = keep.m.ccm;
    t->m.board = keep.m.board;
    t->m.board_ctx = keep.m.board_ctx;
    t->m.log = keep.m.log;
    t->nfix = 0;
    if (uc_context_restore(t->uc, s->ctx) != UC_ERR_OK) {
        twin_mcu_stop(&t->m, 0, "snapshot: Unicorn's context restore failed");
        return -1;
    }
    twin_rebuild_flags(t);
    t->m.irq_dirty = true;
    if (keep.pacing > 0) {
        twin_set_pacing(t, keep.pacing);
    } else {
        t->pacing = 0;
    }
    return 0;
}
