/* models_flash.c - the FLASH interface (RM0090 section 3): reset
 * values, the KEYR unlock and a wrong key, the F405 sector map, erase
 * times, programming that only clears bits, the programming errors,
 * write protection, the OTP area and its lock bytes, injected faults,
 * the caches. */
#include "tests/twin/twin_models.h"

#include <stdio.h>
#include <string.h>

static void unlock(void)
{
    wr(FLASH_R + 0x04, 0x45670123u);
    wr(FLASH_R + 0x04, 0xCDEF89ABu);
}

static void test_flash_reset_and_unlock(void **state)
{
    (void)state;
    assert_int_equal(rd(FLASH_R + 0x00), 0);
    assert_int_equal(rd(FLASH_R + 0x0C), 0);
    assert_int_equal(rd(FLASH_R + 0x10), 0x80000000u);
    assert_int_equal(rd(FLASH_R + 0x14), 0x0FFFAAEDu);
    wr(FLASH_R + 0x10, 1u); /* locked: ignored */
    assert_int_equal(rd(FLASH_R + 0x10), 0x80000000u);
    unlock();
    assert_int_equal(rd(FLASH_R + 0x10), 0);
    wr(FLASH_R + 0x10, 0x80000000u);
    assert_int_equal(rd(FLASH_R + 0x10), 0x80000000u);
    assert_false(M.stopped);
}

static void test_flash_wrong_key(void **state)
{
    (void)state;
    wr(FLASH_R + 0x04, 0x45670123u);
    wr(FLASH_R + 0x04, 0x12345678u);
    assert_true(M.stopped);
    assert_true(M.fl.locked_for_good);
    M.stopped = false;
    unlock(); /* locked until reset */
    assert_int_equal(rd(FLASH_R + 0x10) & 0x80000000u, 0x80000000u);
}

static void test_flash_sector_map(void **state)
{
    (void)state;
    uint32_t st, sz;
    assert_int_equal(twin_flash_sector_of(0x3FFF, &st, &sz), 0);
    assert_int_equal(twin_flash_sector_of(0x4000, &st, &sz), 1);
    assert_int_equal(twin_flash_sector_of(0xC000, &st, &sz), 3);
    assert_int_equal(twin_flash_sector_of(0x10000, &st, &sz), 4);
    assert_int_equal(sz, 64u * 1024u);
    assert_int_equal(twin_flash_sector_of(0x20000, &st, &sz), 5);
    assert_int_equal(sz, 128u * 1024u);
    assert_int_equal(twin_flash_sector_of(0x40000, &st, &sz), 6);
    assert_int_equal(twin_flash_sector_of(0xFFFFF, &st, &sz), 11);
    assert_int_equal(twin_flash_sector_of(0x100000, &st, &sz), -1);
}

static void erase(unsigned sector)
{
    wr(FLASH_R + 0x10, (2u << 8) | 2u | (sector << 3));
    wr(FLASH_R + 0x10, (2u << 8) | 2u | (sector << 3) | (1u << 16));
}

static void test_flash_erase_times(void **state)
{
    (void)state;
    static const uint8_t zeros[16] = {0};
    twin_flash_load(&M, 0x08020000u, zeros, 16);
    twin_flash_load(&M, 0x0801FFF0u, zeros, 16);
    twin_flash_load(&M, 0x08040000u, zeros, 16);
    unlock();
    erase(5);
    assert_true(rd(FLASH_R + 0x0C) & (1u << 16)); /* BSY */
    run_us(990000);
    assert_true(rd(FLASH_R + 0x0C) & (1u << 16));
    run_us(20000);
    assert_int_equal(rd(FLASH_R + 0x0C) & (1u << 16), 0); /* 128 KiB at x32: 1 s typical (DS8626) */
    assert_int_equal(M.flash[0x20000], 0xFF);
    assert_int_equal(M.flash[0x1FFF0], 0x00);     /* sector 4 kept */
    assert_int_equal(M.flash[0x40000], 0x00);     /* sector 6 kept */
    assert_int_equal(rd(FLASH_R + 0x0C) & 1u, 0); /* EOP only with EOPIE */
    assert_int_equal(twin_flash_erase_tu(&M, 1), 250u * TWIN_TU_PER_MS);
    assert_int_equal(twin_flash_erase_tu(&M, 4), 550u * TWIN_TU_PER_MS);
    M.fl.datasheet_max = true;
    assert_int_equal(twin_flash_erase_tu(&M, 5), 2000u * TWIN_TU_PER_MS);
}

static uint32_t flash_word(uint32_t a)
{
    uint32_t v;
    memcpy(&v, M.flash + (a - TWIN_FLASH_BASE), 4);
    return v;
}

static void store(uint32_t a, unsigned size, uint32_t v)
{
    uint8_t out[4];
    twin_mcu_flash_store(&M, a, size, v, out);
}

static void test_flash_program(void **state)
{
    (void)state;
    unlock();
    wr(FLASH_R + 0x10, (2u << 8) | 1u); /* PG, x32 */
    store(0x08060000u, 4, 0x12345678u);
    assert_true(rd(FLASH_R + 0x0C) & (1u << 16));
    run_us(17); /* 16 us typical */
    assert_int_equal(rd(FLASH_R + 0x0C) & (1u << 16), 0);
    assert_int_equal(flash_word(0x08060000u), 0x12345678u);
    store(0x08060000u, 4, 0xFFFF0000u); /* only clears bits */
    run_us(17);
    assert_int_equal(flash_word(0x08060000u), 0x12340000u);
    assert_int_equal(rd(FLASH_R + 0x0C) & 0xF2u, 0);
}

static void test_flash_program_errors(void **state)
{
    (void)state;
    unlock();
    wr(FLASH_R + 0x10, 2u << 8); /* no PG */
    store(0x08060000u, 4, 0);
    assert_true(rd(FLASH_R + 0x0C) & (1u << 7)); /* PGSERR */
    assert_int_equal(flash_word(0x08060000u), 0xFFFFFFFFu);
    wr(FLASH_R + 0x0C, 0xF3u);
    wr(FLASH_R + 0x10, (2u << 8) | 1u);
    store(0x08060000u, 1, 0);                    /* a byte at x32 */
    assert_true(rd(FLASH_R + 0x0C) & (1u << 6)); /* PGPERR */
    store(0x08060002u, 4, 0);
    assert_true(rd(FLASH_R + 0x0C) & (1u << 5)); /* PGAERR */
    assert_int_equal(flash_word(0x08060000u), 0xFFFFFFFFu);
    wr(FLASH_R + 0x0C, 0xF3u);
    assert_int_equal(rd(FLASH_R + 0x0C) & 0xF3u, 0); /* rc_w1 */
}

static void test_flash_write_protection(void **state)
{
    (void)state;
    wr(FLASH_R + 0x08, 0x08192A3Bu);
    wr(FLASH_R + 0x08, 0x4C5D6E7Fu);
    assert_int_equal(rd(FLASH_R + 0x14) & 1u, 0);               /* OPTLOCK clear */
    wr(FLASH_R + 0x14, (0x0FFFAAECu & ~(1u << (16 + 6))) | 2u); /* nWRP6 = 0, OPTSTRT */
    unlock();
    erase(6);
    assert_true(rd(FLASH_R + 0x0C) & (1u << 4)); /* WRPERR */
    assert_int_equal(rd(FLASH_R + 0x0C) & (1u << 16), 0);
    wr(FLASH_R + 0x0C, 0xF3u);
    wr(FLASH_R + 0x10, (2u << 8) | 1u);
    store(0x08040000u, 4, 0);
    assert_true(rd(FLASH_R + 0x0C) & (1u << 4));
    /* the option bytes survive a reset */
    twin_mcu_reset(&M, TWIN_RESET_PIN);
    assert_int_equal(rd(FLASH_R + 0x14) & (1u << 22), 0);
}

static void test_flash_otp(void **state)
{
    (void)state;
    unlock();
    wr(FLASH_R + 0x10, (2u << 8) | 1u);
    store(TWIN_OTP_PAGE, 4, 0xCAFE0001u);
    run_us(20);
    uint32_t v;
    memcpy(&v, M.otp, 4);
    assert_int_equal(v, 0xCAFE0001u);
    wr(FLASH_R + 0x10, 1u);        /* PSIZE x8 for the lock byte */
    store(TWIN_OTP_LOCK, 1, 0x00); /* lock block 0 */
    run_us(20);
    assert_int_equal(M.otp[0x200], 0x00);
    wr(FLASH_R + 0x10, (2u << 8) | 1u);
    store(TWIN_OTP_PAGE + 4, 4, 0);
    assert_true(rd(FLASH_R + 0x0C) & (1u << 4)); /* WRPERR: locked */
    memcpy(&v, M.otp + 4, 4);
    assert_int_equal(v, 0xFFFFFFFFu);
    wr(FLASH_R + 0x0C, 0xF3u);
    store(TWIN_OTP_PAGE + 32, 4, 0x11111111u); /* block 1 is not locked */
    run_us(20);
    memcpy(&v, M.otp + 32, 4);
    assert_int_equal(v, 0x11111111u);
    assert_int_equal(M.otp[0x222], 0x00); /* the flash size: 1024 KiB */
    assert_int_equal(M.otp[0x223], 0x04);
}

static void test_flash_injected_faults(void **state)
{
    (void)state;
    M.faults.erase_error_sectors = 1u << 2;
    unlock();
    erase(2);
    assert_true(rd(FLASH_R + 0x0C) & (1u << 4));
    wr(FLASH_R + 0x0C, 0xF3u);
    M.faults.program_error_addr = 0x08060010u;
    wr(FLASH_R + 0x10, (2u << 8) | 1u);
    store(0x08060010u, 4, 0);
    run_us(20);
    assert_int_equal(rd(FLASH_R + 0x0C) & 0xF3u, 0); /* no flag: the read-back must see it */
    assert_int_equal(flash_word(0x08060010u), 0xFFFFFFFFu);
}

static void test_flash_caches(void **state)
{
    (void)state;
    wr(FLASH_R, (1u << 10) | (1u << 12)); /* DCRST with DCEN on: no effect */
    assert_int_equal(rd(FLASH_R) & (1u << 12), 0);
    wr(FLASH_R, 1u << 12);
    assert_int_equal(rd(FLASH_R) & (1u << 12), 1u << 12);
}

const struct CMUnitTest twin_models_flash[] = {
    T(test_flash_reset_and_unlock), T(test_flash_wrong_key), T(test_flash_sector_map),
    T(test_flash_erase_times),      T(test_flash_program),   T(test_flash_program_errors),
    T(test_flash_write_protection), T(test_flash_otp),       T(test_flash_injected_faults),
    T(test_flash_caches),
};
const size_t twin_models_flash_count = sizeof twin_models_flash / sizeof twin_models_flash[0];
