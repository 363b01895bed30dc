/* models_can.c - bxCAN1 (RM0090 section 32): reset values and the mode
 * handshakes, filters and FIFOs with overrun, filter priorities,
 * transmission and its order, ACK errors to error passive, bus-off and
 * its recovery with and without ABOM, a bit-rate mismatch. */
#include "tests/twin/twin_models.h"

#include <stdio.h>
#include <string.h>

static void can_init_500k(void)
{
    clocks_168();
    wr(RCC + 0x40, 1u << 25);
    wr(CAN1 + 0x000, (rd(CAN1) & ~2u) | 1u); /* out of sleep, INRQ */
}

static twin_can_frame frame(uint32_t id, uint8_t len)
{
    twin_can_frame f = {.id = id, .len = len};
    for (int i = 0; i < 8; i++) {
        f.data[i] = (uint8_t)(i + 1);
    }
    return f;
}

static void test_can_reset_and_modes(void **state)
{
    (void)state;
    wr(RCC + 0x40, 1u << 25);
    assert_int_equal(rd(CAN1 + 0x000), 0x00010002u);
    assert_int_equal(rd(CAN1 + 0x004), 0x00000C02u); /* SLAK, SAMP, RX */
    assert_int_equal(rd(CAN1 + 0x008), 0x1C000000u); /* TME0..2 */
    assert_int_equal(rd(CAN1 + 0x01C), 0x01230000u);
    assert_int_equal(rd(CAN1 + 0x200), 0x2A1C0E01u);
    assert_int_equal(rd(CAN1 + 0x00C), 0);
    /* BTR only in initialisation mode */
    wr(CAN1 + 0x01C, 0x00190005u);
    assert_int_equal(rd(CAN1 + 0x01C), 0x01230000u);
    clocks_168();
    wr(CAN1 + 0x000, 1u);                        /* SLEEP cleared, INRQ */
    assert_int_equal(rd(CAN1 + 0x004) & 3u, 2u); /* not yet */
    run_us(60);                                  /* 11 recessive bits at the reset BTR's rate */
    assert_int_equal(rd(CAN1 + 0x004) & 3u, 1u); /* INAK */
    wr(CAN1 + 0x01C, 0x001A0005u);               /* 500 kbit/s at 42 MHz: BRP 6, BS1 11, BS2 2 */
    assert_int_equal(twin_can_node_bitrate(&M), 500000u);
    wr(CAN1 + 0x000, 0); /* leave: 11 recessive bits, 22 us */
    run_us(10);
    assert_int_equal(rd(CAN1 + 0x004) & 1u, 1u);
    run_us(20);
    assert_int_equal(rd(CAN1 + 0x004) & 3u, 0u);
    wr(CAN1 + 0x000, 2u); /* SLEEP */
    run_us(1);
    assert_int_equal(rd(CAN1 + 0x004) & 3u, 2u);
    assert_true(rd(CAN1 + 0x004) & (1u << 4)); /* SLAKI */
}

static void can_normal_with_filter(uint32_t fr1)
{
    can_init_500k();
    run_us(100);
    wr(CAN1 + 0x01C, 0x001A0005u);
    wr(CAN1 + 0x000, 1u | (1u << 3) | (1u << 6)); /* INRQ, RFLM, ABOM */
    wr(CAN1 + 0x200, rd(CAN1 + 0x200) | 1u);      /* FINIT */
    wr(CAN1 + 0x21C, 0);
    wr(CAN1 + 0x240, fr1);
    wr(CAN1 + 0x244, fr1);
    wr(CAN1 + 0x21C, 1u);
    wr(CAN1 + 0x200, rd(CAN1 + 0x200) & ~1u);
    wr(CAN1 + 0x014, 0xFu | (7u << 8) | (1u << 15));
    wr(CAN1 + 0x000, (1u << 3) | (1u << 6));
    run_us(50);
    assert_int_equal(rd(CAN1 + 0x004) & 3u, 0u);
}

/* a 16-bit mask filter: the node bits of 0x025 (id 0x020..0x03F) */
#define FILTER_NODE1 ((0x7E0u << 5 | 0x8u) << 16 | (0x020u << 5))

static void test_can_filters_and_fifo(void **state)
{
    (void)state;
    can_normal_with_filter(FILTER_NODE1);
    twin_can_frame f = frame(0x025, 8), g = frame(0x045, 8);
    assert_true(twin_can_host_send(&M, &g)); /* another node's: filtered out */
    assert_true(twin_can_host_send(&M, &f));
    run_us(600);
    assert_int_equal(rd(CAN1 + 0x00C) & 3u, 1u); /* FMP0 */
    assert_int_equal(rd(CAN1 + 0x1B0) >> 21, 0x025u);
    assert_int_equal(rd(CAN1 + 0x1B4) & 0xFu, 8u);
    assert_int_equal((rd(CAN1 + 0x1B4) >> 8) & 0xFFu, 0u); /* FMI 0 */
    assert_int_equal(rd(CAN1 + 0x1B8), 0x04030201u);
    assert_true(M.core.level[TWIN_IRQ_CAN1_RX0]);
    /* three more: full, then an overrun; RFLM keeps the old ones */
    for (unsigned i = 0; i < 3; i++) {
        twin_can_frame h = frame(0x026 + i, 1);
        assert_true(twin_can_host_send(&M, &h));
    }
    run_us(1000);
    assert_int_equal(rd(CAN1 + 0x00C) & 3u, 3u);
    assert_true(rd(CAN1 + 0x00C) & (1u << 3)); /* FULL0 */
    assert_true(rd(CAN1 + 0x00C) & (1u << 4)); /* FOVR0 */
    wr(CAN1 + 0x00C, 1u << 5);                 /* RFOM */
    assert_int_equal(rd(CAN1 + 0x00C) & 3u, 2u);
    assert_int_equal(rd(CAN1 + 0x1B0) >> 21, 0x026u);
    wr(CAN1 + 0x00C, 1u << 5);
    assert_int_equal(rd(CAN1 + 0x1B0) >> 21, 0x027u); /* 0x028 was the one lost */
    wr(CAN1 + 0x00C, (1u << 3) | (1u << 4));          /* rc_w1 */
    assert_int_equal(rd(CAN1 + 0x00C) & 0x18u, 0u);
}

static void test_can_filter_priorities(void **state)
{
    (void)state;
    can_init_500k();
    run_us(100);
    wr(CAN1 + 0x01C, 0x001A0005u);
    wr(CAN1 + 0x200, rd(CAN1 + 0x200) | 1u);
    /* bank 0: 16-bit mask (FIFO 0) accepting all; bank 1: 32-bit list (FIFO 1) of 0x123 */
    wr(CAN1 + 0x20C, 2u);
    wr(CAN1 + 0x204, 2u);
    wr(CAN1 + 0x214, 2u);
    wr(CAN1 + 0x240, 0);
    wr(CAN1 + 0x244, 0);
    wr(CAN1 + 0x248, 0x123u << 21);
    wr(CAN1 + 0x24C, 0x456u << 21);
    wr(CAN1 + 0x21C, 3u);
    wr(CAN1 + 0x200, rd(CAN1 + 0x200) & ~1u);
    wr(CAN1 + 0x000, 0);
    run_us(50);
    twin_can_frame f = frame(0x456, 2);
    assert_true(twin_can_host_send(&M, &f));
    run_us(300);
    /* the 32-bit list wins over the 16-bit mask (32.7.4): FIFO 1, its
     * second filter: FMI 1 in FIFO 1's numbering */
    assert_int_equal(rd(CAN1 + 0x010) & 3u, 1u);
    assert_int_equal(rd(CAN1 + 0x00C) & 3u, 0u);
    assert_int_equal((rd(CAN1 + 0x1C4) >> 8) & 0xFFu, 1u);
    /* FM1R written outside FINIT: ignored */
    wr(CAN1 + 0x204, 0);
    assert_int_equal(rd(CAN1 + 0x204), 2u);
}

static void test_can_transmit(void **state)
{
    (void)state;
    can_normal_with_filter(FILTER_NODE1);
    wr(CAN1 + 0x184, 8);
    wr(CAN1 + 0x188, 0x44332211u);
    wr(CAN1 + 0x18C, 0x88776655u);
    wr(CAN1 + 0x180, (0x030u << 21) | 1u);       /* TXRQ */
    assert_false(rd(CAN1 + 0x008) & (1u << 26)); /* TME0 clear: pending */
    run_us(300);
    uint32_t tsr = rd(CAN1 + 0x008);
    assert_true(tsr & 1u);         /* RQCP0 */
    assert_true(tsr & 2u);         /* TXOK0 */
    assert_true(tsr & (1u << 26)); /* TME0 */
    assert_true(M.core.level[TWIN_IRQ_CAN1_TX]);
    twin_can_frame f;
    twin_time t;
    assert_true(twin_can_host_recv(&M, &f, &t));
    assert_int_equal(f.id, 0x030u);
    assert_int_equal(f.data[7], 0x88);
    wr(CAN1 + 0x008, 1u); /* RQCP0 rc_w1 clears TXOK0 too */
    assert_int_equal(rd(CAN1 + 0x008) & 3u, 0u);
    /* a stuffed 8-byte standard frame: 111..135 bits at 2 us */
    assert_in_range(twin_can_frame_bits(&f), 111, 135);
}

static void test_can_no_ack_error_passive(void **state)
{
    (void)state;
    can_normal_with_filter(FILTER_NODE1);
    M.can.host_acks = false;
    wr(CAN1 + 0x184, 1);
    wr(CAN1 + 0x180, (0x030u << 21) | 1u);
    run_us(20000);
    uint32_t esr = rd(CAN1 + 0x018);
    /* ACK errors: +8 each up to error passive, then no more (ISO 11898-1) */
    assert_int_equal((esr >> 16) & 0xFFu, 128u);
    assert_true(esr & 2u);                       /* EPVF */
    assert_false(esr & 4u);                      /* never bus-off */
    assert_int_equal((esr >> 4) & 7u, 3u);       /* LEC: acknowledgement error */
    assert_false(rd(CAN1 + 0x008) & (1u << 26)); /* still pending: retransmitted */
    M.can.host_acks = true;
    run_us(1000);
    assert_true(rd(CAN1 + 0x008) & 2u); /* delivered once acknowledged */
}

static void test_can_bus_off_recovery(void **state)
{
    (void)state;
    can_normal_with_filter(FILTER_NODE1);
    M.faults.can_tx_errors = true;
    wr(CAN1 + 0x184, 1);
    wr(CAN1 + 0x180, (0x030u << 21) | 1u);
    run_us(2000);
    uint32_t esr = rd(CAN1 + 0x018);
    assert_true(esr & 4u);                     /* BOFF after 32 errors */
    assert_true(rd(CAN1 + 0x004) & (1u << 2)); /* ERRI (BOFIE) */
    assert_true(M.core.level[TWIN_IRQ_CAN1_SCE]);
    M.faults.can_tx_errors = false;
    /* ABOM: back after 128 x 11 recessive bits (2.8 ms at 500 kbit/s) */
    run_us(2000);
    assert_true(rd(CAN1 + 0x018) & 4u);
    run_us(1500);
    esr = rd(CAN1 + 0x018);
    assert_false(esr & 4u);
    assert_true(rd(CAN1 + 0x008) & 2u); /* and the queued frame went out */
}

static void test_can_bus_off_without_abom(void **state)
{
    (void)state;
    can_normal_with_filter(FILTER_NODE1);
    wr(CAN1 + 0x000, 1u); /* INRQ, ABOM off */
    run_us(50);
    wr(CAN1 + 0x000, 0);
    run_us(50);
    M.faults.can_tx_errors = true;
    wr(CAN1 + 0x184, 1);
    wr(CAN1 + 0x180, (0x030u << 21) | 1u);
    run_us(2000);
    M.faults.can_tx_errors = false;
    run_us(10000);
    assert_true(rd(CAN1 + 0x018) & 4u); /* stays off until the software acts */
    wr(CAN1 + 0x000, 1u);
    run_us(50);
    wr(CAN1 + 0x000, 0);
    run_us(3000);
    assert_false(rd(CAN1 + 0x018) & 4u);
}

static void test_can_bit_rate_mismatch(void **state)
{
    (void)state;
    can_init_500k();
    run_us(100);
    wr(CAN1 + 0x01C, 0x001A000Bu); /* 250 kbit/s on a 500 kbit/s bus */
    wr(CAN1 + 0x000, 0);
    run_us(100);
    wr(CAN1 + 0x184, 1);
    wr(CAN1 + 0x180, (0x030u << 21) | 1u);
    run_us(5000);
    assert_false(rd(CAN1 + 0x008) & 2u); /* never through */
    assert_true(M.can.rate_mismatch > 0);
    assert_true(((rd(CAN1 + 0x018) >> 16) & 0xFFu) > 0);
}

static void test_can_transmit_order(void **state)
{
    (void)state;
    can_normal_with_filter(FILTER_NODE1);
    M.can.host_acks = false; /* hold everything pending first */
    wr(CAN1 + 0x184, 0);
    wr(CAN1 + 0x180, (0x300u << 21) | 1u);
    wr(CAN1 + 0x194, 0);
    wr(CAN1 + 0x190, (0x100u << 21) | 1u);
    M.can.host_acks = true;
    run_us(1000);
    twin_can_frame f;
    /* TXFP = 0: the lower identifier first (the first was on the wire already) */
    assert_true(twin_can_host_recv(&M, &f, NULL));
    assert_true(twin_can_host_recv(&M, &f, NULL));
    assert_false(twin_can_host_recv(&M, &f, NULL));
}

const struct CMUnitTest twin_models_can[] = {
    T(test_can_reset_and_modes),      T(test_can_filters_and_fifo),
    T(test_can_filter_priorities),    T(test_can_transmit),
    T(test_can_no_ack_error_passive), T(test_can_bus_off_recovery),
    T(test_can_bus_off_without_abom), T(test_can_bit_rate_mismatch),
    T(test_can_transmit_order),
};
const size_t twin_models_can_count = sizeof twin_models_can / sizeof twin_models_can[0];
