/* test_slcan_dev.c - the qemu-netduinoplus2 board's SLCAN adapter codec
 * (boards/qemu-netduinoplus2/slcan_dev.c) on the host: every command and
 * its answer open and closed, frames of every kind and length both ways,
 * the malformed lines, framing (LF, empty lines, over-long lines), and
 * python-can's set-up sequence. Prints one PASS/FAIL line; exit 0 on pass. */
#include <stdio.h>
#include <string.h>

#include "boards/qemu-netduinoplus2/slcan_dev.h"

static int failures;
static int checks;

#define CHECK(cond, ...)                                    \
    do {                                                    \
        checks++;                                           \
        if (!(cond)) {                                      \
            failures++;                                     \
            fprintf(stderr, "%s:%d: ", __FILE__, __LINE__); \
            fprintf(stderr, __VA_ARGS__);                   \
            fputc('\n', stderr);                            \
        }                                                   \
    } while (0)

/* What the adapter answered to a whole input, concatenated, and the frames
 * it put on the bus. */
typedef struct {
    char text[512];
    size_t len;
    hal_can_frame frames[16];
    unsigned n_frames;
} result;

static result feed(slcan_dev *d, const char *in, size_t n)
{
    result r;
    memset(&r, 0, sizeof r);
    for (size_t i = 0; i < n; i++) {
        slcan_dev_out o;
        memset(&o, 0x5A, sizeof o);
        if (!slcan_dev_feed(d, (uint8_t)in[i], &o)) {
            continue;
        }
        CHECK(o.reply_len >= 1 && o.reply_len <= SLCAN_DEV_MAX_REPLY, "reply length %u", o.reply_len);
        if (r.len + o.reply_len < sizeof r.text) {
            memcpy(&r.text[r.len], o.reply, o.reply_len);
            r.len += o.reply_len;
        }
        if (o.has_frame && r.n_frames < 16) {
            r.frames[r.n_frames++] = o.frame;
        }
    }
    r.text[r.len] = '\0';
    return r;
}

static result feeds(slcan_dev *d, const char *in)
{
    return feed(d, in, strlen(in));
}

static void expect(slcan_dev *d, const char *in, const char *want)
{
    result r = feeds(d, in);
    CHECK(strcmp(r.text, want) == 0, "%s -> got \"%s\", want \"%s\"", in, r.text, want);
}

static void test_commands_closed(void)
{
    slcan_dev d;
    slcan_dev_init(&d);
    expect(&d, "V\r", "V2001\r");
    expect(&d, "N\r", "NQEMU\r");
    expect(&d, "F\r", "\a"); /* closed */
    expect(&d, "Z0\r", "\r");
    expect(&d, "Z1\r", "\a");
    expect(&d, "Z2\r", "\a");
    expect(&d, "s011C\r", "\a");
    expect(&d, "C\r", "\r");
    expect(&d, "t1230\r", "\a"); /* frames need an open channel */
    /* bus rate unknown: any S0..S8 */
    for (char c = '0'; c <= '8'; c++) {
        char cmd[4] = {'S', c, '\r', 0};
        expect(&d, cmd, "\r");
    }
    expect(&d, "S9\r", "\a");
    expect(&d, "S\r", "\a");
    expect(&d, "S66\r", "\a");
    /* bus rate known: only its code */
    slcan_dev_set_bitrate(&d, 500000);
    expect(&d, "S6\r", "\r");
    expect(&d, "S5\r", "\a");
    expect(&d, "S8\r", "\a");
    slcan_dev_set_bitrate(&d, 1000000);
    expect(&d, "S8\r", "\r");
    expect(&d, "S7\r", "\a"); /* S7 is 800k, not 1M or 750k */
    CHECK(slcan_dev_code_bitrate(7) == 800000, "S7");
    CHECK(slcan_dev_code_bitrate(9) == 0, "S9");
}

static void test_open_close(void)
{
    slcan_dev d;
    slcan_dev_init(&d);
    slcan_dev_set_bitrate(&d, 500000);
    CHECK(!slcan_dev_forwarding(&d), "closed forwards");
    /* python-can 4: C S6 O, then O again */
    expect(&d, "C\rS6\rO\rO\r", "\r\r\r\a");
    CHECK(d.mode == SLCAN_DEV_OPEN && slcan_dev_forwarding(&d), "open");
    expect(&d, "S6\r", "\a"); /* no rate change while open */
    expect(&d, "L\r", "\a");
    expect(&d, "F\r", "F00\r");
    slcan_dev_raise(&d, SLCAN_DEV_F_RX_FULL);
    expect(&d, "F\r", "F01\r");
    expect(&d, "F\r", "F00\r");   /* cleared by reading */
    expect(&d, "V\r", "V2001\r"); /* open or not */
    expect(&d, "C\r", "\r");
    expect(&d, "C\r", "\r"); /* idempotent */
    expect(&d, "L\r", "\r");
    CHECK(d.mode == SLCAN_DEV_LISTEN && slcan_dev_forwarding(&d), "listen");
    expect(&d, "t1230\r", "\a"); /* listen-only: nothing from the host */
    expect(&d, "O\r", "\a");
    expect(&d, "C\rO\r", "\r\r");
    expect(&d, "O1\r", "\a");
    expect(&d, "C1\r", "\a");
    expect(&d, "V2\r", "\a");
    expect(&d, "N1\r", "\a");
    expect(&d, "F1\r", "\a");
}

static int same(const hal_can_frame *a, const hal_can_frame *b)
{
    return a->id == b->id && a->len == b->len && a->flags == b->flags && memcmp(a->data, b->data, sizeof a->data) == 0;
}

static void test_frames_from_host(void)
{
    slcan_dev d;
    slcan_dev_init(&d);
    expect(&d, "O\r", "\r");
    result r = feeds(&d, "t12380102030405060708\r");
    CHECK(strcmp(r.text, "z\r") == 0 && r.n_frames == 1, "t8 %s", r.text);
    CHECK(r.frames[0].id == 0x123 && r.frames[0].len == 8 && r.frames[0].flags == 0, "t8 fields");
    for (int i = 0; i < 8; i++) {
        CHECK(r.frames[0].data[i] == i + 1, "t8 data %d", i);
    }
    r = feeds(&d, "t7ff0\r");
    CHECK(strcmp(r.text, "z\r") == 0 && r.n_frames == 1 && r.frames[0].id == 0x7FF && r.frames[0].len == 0, "t0");
    r = feeds(&d, "t0223aBcDeF\r"); /* either case */
    CHECK(r.n_frames == 1 && r.frames[0].data[0] == 0xAB && r.frames[0].data[1] == 0xCD && r.frames[0].data[2] == 0xEF,
          "hex case");
    r = feeds(&d, "r1005\r");
    CHECK(strcmp(r.text, "z\r") == 0 && r.n_frames == 1 && r.frames[0].flags == HAL_CAN_FLAG_RTR &&
              r.frames[0].len == 5,
          "r");
    r = feeds(&d, "T1FFFFFFF2BEEF\r");
    CHECK(strcmp(r.text, "Z\r") == 0 && r.n_frames == 1 && r.frames[0].id == 0x1FFFFFFF &&
              r.frames[0].flags == HAL_CAN_FLAG_EXT && r.frames[0].len == 2,
          "T");
    r = feeds(&d, "R000000018\r");
    CHECK(strcmp(r.text, "Z\r") == 0 && r.n_frames == 1 && r.frames[0].flags == (HAL_CAN_FLAG_EXT | HAL_CAN_FLAG_RTR) &&
              r.frames[0].len == 8,
          "R");
    /* every standard id and dlc round-trips through the encoder */
    unsigned bad = 0;
    for (uint32_t id = 0; id <= 0x7FF; id++) {
        for (uint8_t len = 0; len <= 8; len++) {
            hal_can_frame f = {.id = id, .len = len, .flags = (id & 1) ? HAL_CAN_FLAG_RTR : 0};
            for (unsigned i = 0; i < 8; i++) {
                f.data[i] = (id & 1) || i >= len ? 0 : (uint8_t)(id * 7 + i * 31);
            }
            char line[SLCAN_DEV_FRAME_LINE];
            size_t n = slcan_dev_encode(&f, line);
            r = feed(&d, line, n);
            if (n == 0 || r.n_frames != 1 || !same(&r.frames[0], &f)) {
                bad++;
            }
        }
    }
    CHECK(bad == 0, "%u standard frames did not round-trip", bad);
}

static void test_malformed(void)
{
    static const char *const bad[] = {
        "t12\r",
        "t123\r",
        "t1239\r",
        "t12301\r",
        "t1231\r",
        "t1231GG\r",
        "t800"
        "0\r",
        "t12310203\r",
        "r1239\r",
        "r12310\r",
        "T2000000000\r",
        "T1FFFFFFF\r",
        "R1234567\r",
        "x\r",
        "?\r",
        "\x01\r",
        "\xff\r",
        "O\x01\r",
        "t12\x03"
        "1A\r",
        " \r",
        "o\r",
    };
    slcan_dev d;
    slcan_dev_init(&d);
    expect(&d, "O\r", "\r");
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        result r = feeds(&d, bad[i]);
        CHECK(strcmp(r.text, "\a") == 0 && r.n_frames == 0, "malformed #%zu -> \"%s\"", i, r.text);
    }
    CHECK(d.mode == SLCAN_DEV_OPEN, "malformed lines change nothing");
}

static void test_framing(void)
{
    slcan_dev d;
    slcan_dev_init(&d);
    expect(&d, "\r\r\r", "");                   /* empty lines: no reply */
    expect(&d, "V\r\nN\r\n", "V2001\rNQEMU\r"); /* CR LF */
    expect(&d, "\nV\r", "V2001\r");
    /* over-long: one BEL, then in step again */
    char longl[128];
    memset(longl, '1', sizeof longl);
    longl[0] = 't';
    longl[100] = '\r';
    longl[101] = 'V';
    longl[102] = '\r';
    result r = feed(&d, longl, 103);
    CHECK(strcmp(r.text, "\aV2001\r") == 0, "over-long -> \"%s\"", r.text);
    /* exactly 26 characters is fine (T + 8 + 1 + 16), 27 is not */
    expect(&d, "O\r", "\r");
    expect(&d, "T0000012380011223344556677\r", "Z\r");
    expect(&d, "T0000012380011223344556677F\r", "\a");
    /* byte at a time = all at once */
    slcan_dev a, b;
    slcan_dev_init(&a);
    slcan_dev_init(&b);
    const char *script = "C\rS6\rO\rt1232AABB\rF\rV\rxx\rC\r";
    result whole = feeds(&a, script);
    char acc[256] = "";
    for (const char *p = script; *p; p++) {
        result one = feed(&b, p, 1);
        strcat(acc, one.text);
    }
    CHECK(strcmp(whole.text, acc) == 0, "bytewise \"%s\" vs \"%s\"", acc, whole.text);
}

/* !T, the board's debug command that stops the tick (the watchdog test):
 * in any mode, only the exact line, and no other line asks for it. */
static void test_stop_tick(void)
{
    slcan_dev d;
    slcan_dev_init(&d);
    const char *lines[] = {"!T\r", "O\r", "!T\r", "!T\r"};
    for (unsigned i = 0; i < 4; i++) {
        unsigned stops = 0;
        for (const char *p = lines[i]; *p; p++) {
            slcan_dev_out o;
            memset(&o, 0x5A, sizeof o);
            if (slcan_dev_feed(&d, (uint8_t)*p, &o) && o.stop_tick) {
                stops++;
                CHECK(o.reply_len == 1 && o.reply[0] == '\r', "!T answers CR");
                CHECK(!o.has_frame, "!T puts nothing on the bus");
            }
        }
        CHECK(stops == (i == 1 ? 0u : 1u), "line %u: %u stops", i, stops);
    }
    const char *not_stop[] = {"!\r", "!t\r", "!TT\r", "!X\r", "V\r", "t1230\r", "F\r", "C\r"};
    for (unsigned i = 0; i < sizeof not_stop / sizeof not_stop[0]; i++) {
        for (const char *p = not_stop[i]; *p; p++) {
            slcan_dev_out o;
            memset(&o, 0x5A, sizeof o);
            if (slcan_dev_feed(&d, (uint8_t)*p, &o)) {
                CHECK(!o.stop_tick, "%s does not stop the tick", not_stop[i]);
            }
        }
    }
    expect(&d, "!T0\r", "\a");
}

/* !Ixx, the stand-in for the digital inputs: two hex digits 00..1F, CR,
 * the levels handed over; anything else BEL and nothing set. */
static void test_set_inputs(void)
{
    slcan_dev d;
    slcan_dev_init(&d);
    static const struct {
        const char *line;
        int inputs; /* -1: refused */
    } cases[] = {{"!I00\r", 0x00}, {"!I1F\r", 0x1F}, {"!I05\r", 0x05}, {"!I0a\r", 0x0A}, {"!I20\r", -1},
                 {"!IFF\r", -1},   {"!I1\r", -1},    {"!I123\r", -1},  {"!I\r", -1},     {"!IGG\r", -1}};
    for (unsigned i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        bool seen = false;
        for (const char *p = cases[i].line; *p; p++) {
            slcan_dev_out o;
            memset(&o, 0x5A, sizeof o);
            if (slcan_dev_feed(&d, (uint8_t)*p, &o)) {
                seen = true;
                if (cases[i].inputs < 0) {
                    CHECK(!o.set_inputs && o.reply_len == 1 && o.reply[0] == '\a', "%s: BEL, nothing set",
                          cases[i].line);
                } else {
                    CHECK(o.set_inputs && o.inputs == cases[i].inputs && o.reply_len == 1 && o.reply[0] == '\r',
                          "%s: CR, inputs 0x%02X", cases[i].line, cases[i].inputs);
                    CHECK(!o.has_frame && !o.stop_tick, "%s: nothing else", cases[i].line);
                }
            }
        }
        CHECK(seen, "%s answered", cases[i].line);
    }
}

static void test_encode(void)
{
    char line[SLCAN_DEV_FRAME_LINE + 1];
    hal_can_frame f = {.id = 0x021, .len = 5, .data = {0x01, 0x0A, 0xB0, 0xFF, 0x00}};
    size_t n = slcan_dev_encode(&f, line);
    line[n] = 0;
    CHECK(strcmp(line, "t0215010AB0FF00\r") == 0, "t: %s", line);
    f = (hal_can_frame){.id = 0x1ABCDEF0, .len = 8, .flags = HAL_CAN_FLAG_EXT, .data = {1, 2, 3, 4, 5, 6, 7, 8}};
    n = slcan_dev_encode(&f, line);
    line[n] = 0;
    CHECK(n == SLCAN_DEV_FRAME_LINE && strcmp(line, "T1ABCDEF080102030405060708\r") == 0, "T: %s", line);
    f = (hal_can_frame){.id = 0x7FF, .len = 3, .flags = HAL_CAN_FLAG_RTR};
    n = slcan_dev_encode(&f, line);
    line[n] = 0;
    CHECK(strcmp(line, "r7FF3\r") == 0, "r: %s", line);
    f = (hal_can_frame){.id = 0x800, .len = 0};
    CHECK(slcan_dev_encode(&f, line) == 0, "id range");
    f = (hal_can_frame){.id = 1, .len = 9};
    CHECK(slcan_dev_encode(&f, line) == 0, "len 9");
    f = (hal_can_frame){.id = 1, .len = 0, .flags = 0x80};
    CHECK(slcan_dev_encode(&f, line) == 0, "flags");
}

int main(void)
{
    test_commands_closed();
    test_open_close();
    test_frames_from_host();
    test_malformed();
    test_framing();
    test_encode();
    test_stop_tick();
    test_set_inputs();
    printf("%s: test_slcan_dev: %d checks, %d failed\n", failures ? "FAIL" : "PASS", checks, failures);
    return failures ? 1 : 0;
}
