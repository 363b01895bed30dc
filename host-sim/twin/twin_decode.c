/* twin_decode.c - what Capstone reads in the code the CPU runs: each
 * block's modelled cycles (the cost table of twin.h), the flash halfwords
 * it covers (coverage), and, when the run stops on an access, the
 * instruction of the block that made it (its PC for the message). */
#include <stdlib.h>
#include <string.h>

#include "host-sim/twin/twin_engine.h"

/* ---- diagnostics: the instruction behind an access ---- */

static int uc_of_cs(unsigned r)
{
    if (r >= ARM_REG_R0 && r <= ARM_REG_R12) {
        return UC_ARM_REG_R0 + (int)(r - ARM_REG_R0);
    }
    switch (r) {
    case ARM_REG_SP:
        return UC_ARM_REG_SP;
    case ARM_REG_LR:
        return UC_ARM_REG_LR;
    case ARM_REG_PC:
        return UC_ARM_REG_PC;
    default:
        return -1;
    }
}

/* The PC of the instruction in the current block whose effective address
 * is addr, from the registers as they are at the access (Unicorn syncs
 * them before a load or store's slow path). The block's start if none
 * matches. */
static uint32_t locate(twin *t, uint32_t addr)
{
    const uint8_t *code = twin_host_ptr(t, t->cur_block, t->cur_size);
    if (!code || !t->cur_size) {
        return t->cur_block;
    }
    cs_insn *insn;
    size_t n = cs_disasm(t->cs, code, t->cur_size, t->cur_block, 0, &insn);
    uint32_t found = t->cur_block;
    for (size_t i = 0; i < n; i++) {
        cs_arm *a = &insn[i].detail->arm;
        for (int k = 0; k < a->op_count; k++) {
            cs_arm_op *op = &a->operands[k];
            if (op->type != ARM_OP_MEM) {
                continue;
            }
            int br = uc_of_cs(op->mem.base);
            if (br < 0) {
                continue;
            }
            uint32_t base = br == UC_ARM_REG_PC ? (uint32_t)((insn[i].address + 4) & ~3ull) : twin_reg(t, br);
            uint32_t idx = 0;
            int ir = op->mem.index != ARM_REG_INVALID ? uc_of_cs(op->mem.index) : -1;
            if (ir >= 0) {
                idx = twin_reg(t, ir) << op->mem.lshift;
            }
            uint32_t ea = base + (uint32_t)op->mem.disp;
            ea = op->mem.scale < 0 ? ea - idx : ea + idx;
            if (ea <= addr && addr < ea + 8) {
                found = (uint32_t)insn[i].address;
                i = n;
                break;
            }
        }
        if (i < n && (insn[i].id == ARM_INS_PUSH || insn[i].id == ARM_INS_POP || insn[i].id == ARM_INS_LDM ||
                      insn[i].id == ARM_INS_STM || insn[i].id == ARM_INS_STMDB)) {
            uint32_t sp = twin_reg(t, UC_ARM_REG_SP);
            if (addr >= sp - 64 && addr < sp + 64) {
                found = (uint32_t)insn[i].address;
            }
        }
    }
    if (n) {
        cs_free(insn, n);
    }
    return found;
}

uint32_t twin_locate(twin *t, uint32_t addr)
{
    return locate(t, addr);
}

void twin_note_stop(twin *t, uint32_t addr)
{
    if (t->located) {
        return;
    }
    t->located = true;
    t->stop_pc = locate(t, addr);
    size_t l = strlen(t->m.stop_msg);
    snprintf(t->m.stop_msg + l, sizeof t->m.stop_msg - l, " [PC 0x%08X]", t->stop_pc);
}

/* ---- cycles of a block ---- */

twin_blk *twin_block_of(twin *t, uint32_t addr, uint32_t size)
{
    uint32_t mask = (1u << TWIN_BLOCK_CACHE_BITS) - 1u;
    uint32_t h = (addr >> 1) * 2654435761u;
    for (uint32_t i = 0; i < 64; i++) {
        twin_blk *b = &t->cache[(h + i) & mask];
        if (b->used && b->addr == addr && b->size == size) {
            return b;
        }
        if (!b->used) {
            b->used = true;
            b->addr = addr;
            b->size = size;
            b->acr = UINT32_MAX;
            const uint8_t *code = twin_host_ptr(t, addr, size);
            b->n = b->extra = 0;
            if (code) {
                cs_insn *insn;
                size_t n = cs_disasm(t->cs, code, size, addr, 0, &insn);
                for (size_t k = 0; k < n; k++) {
                    cs_arm *a = &insn[k].detail->arm;
                    switch (insn[k].id) {
                    case ARM_INS_PUSH:
                    case ARM_INS_POP:
                    case ARM_INS_LDM:
                    case ARM_INS_LDMDB:
                    case ARM_INS_STM:
                    case ARM_INS_STMDB:
                        b->extra += (uint32_t)a->op_count;
                        break;
                    case ARM_INS_SDIV:
                    case ARM_INS_UDIV:
                        b->extra += 6;
                        break;
                    case ARM_INS_LDRD:
                    case ARM_INS_STRD:
                    case ARM_INS_TBB:
                    case ARM_INS_TBH:
                        b->extra += 2;
                        break;
                    default:
                        for (int o = 0; o < a->op_count; o++) {
                            if (a->operands[o].type == ARM_OP_MEM) {
                                b->extra += 1;
                                break;
                            }
                        }
                        break;
                    }
                }
                b->n = (uint32_t)n;
                if (n) {
                    cs_free(insn, n);
                }
                /* code Capstone could not decode: count the halfwords' lengths */
                if (!n) {
                    for (uint32_t o = 0; o < size;) {
                        uint16_t hw = (uint16_t)(code[o] | code[o + 1] << 8);
                        o += ((hw >> 11) >= 0x1D) ? 4u : 2u;
                        b->n++;
                    }
                }
                /* coverage: the flash halfwords of this block */
                if (addr >= TWIN_FLASH_BASE && addr + size <= TWIN_FLASH_BASE + TWIN_FLASH_SIZE) {
                    for (uint32_t o = 0; o < size; o += 2) {
                        uint32_t hwi = (addr - TWIN_FLASH_BASE + o) / 2;
                        t->cover[hwi >> 3] |= (uint8_t)(1u << (hwi & 7u));
                    }
                }
            }
            return b;
        }
    }
    /* a crowded neighbourhood: replace the first */
    twin_blk *b = &t->cache[h & mask];
    b->used = false;
    return twin_block_of(t, addr, size);
}

uint32_t twin_block_cycles(twin *t, twin_blk *b)
{
    uint32_t acr = t->m.fl.acr;
    if (b->acr == acr) {
        return b->cycles;
    }
    uint32_t c = b->n + b->extra + 2u;
    if (twin_in_flash(b->addr) && !(acr & (1u << 9))) {
        uint32_t ws = acr & 7u;
        c += ws * (1u + (b->size + 15u) / 16u);
    }
    b->acr = acr;
    b->cycles = c;
    return c;
}

/* ---- coverage ---- */

bool twin_executed(const twin *t, uint32_t addr)
{
    if (addr < TWIN_FLASH_BASE || addr >= TWIN_FLASH_BASE + TWIN_FLASH_SIZE) {
        return false;
    }
    uint32_t hwi = (addr - TWIN_FLASH_BASE) / 2;
    return (t->cover[hwi >> 3] >> (hwi & 7u)) & 1u;
}

int twin_write_coverage(const twin *t, const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f) {
        return -1;
    }
    uint32_t start = 0;
    bool in = false;
    for (uint32_t a = TWIN_FLASH_BASE; a < TWIN_FLASH_BASE + TWIN_FLASH_SIZE; a += 2) {
        bool e = twin_executed(t, a);
        if (e && !in) {
            start = a;
            in = true;
        } else if (!e && in) {
            fprintf(f, "0x%08X 0x%08X\n", start, a);
            in = false;
        }
    }
    if (in) {
        fprintf(f, "0x%08X 0x%08X\n", start, TWIN_FLASH_BASE + TWIN_FLASH_SIZE);
    }
    return fclose(f) == 0 ? 0 : -1;
}
