/* slcan_dev.c - see slcan_dev.h. */
#include "boards/qemu-netduinoplus2/slcan_dev.h"

#define CR  '\r'
#define LF  '\n'
#define BEL '\a'

static const uint32_t BITRATES[9] = {
    10000, 20000, 50000, 100000, 125000, 250000, 500000, 800000, 1000000,
};

static const char HEX[16] = "0123456789ABCDEF";

uint32_t slcan_dev_code_bitrate(unsigned code)
{
    return code < 9 ? BITRATES[code] : 0;
}

void slcan_dev_init(slcan_dev *d)
{
    d->mode = SLCAN_DEV_CLOSED;
    d->len = 0;
    d->discarding = false;
    d->flags = 0;
    d->bus_bitrate = 0;
}

void slcan_dev_set_bitrate(slcan_dev *d, uint32_t bitrate)
{
    d->bus_bitrate = bitrate;
}

void slcan_dev_raise(slcan_dev *d, uint8_t flags)
{
    d->flags |= flags;
}

/* 0..15, or -1 for anything but a hex digit (either case). */
static int hexval(char c)
{
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'A' && c <= 'F') {
        return c - 'A' + 10;
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    return -1;
}

/* n hex digits at s into *v; false if one is not a digit. */
static bool hexn(const char *s, unsigned n, uint32_t *v)
{
    uint32_t x = 0;
    for (unsigned i = 0; i < n; i++) {
        int h = hexval(s[i]);
        if (h < 0) {
            return false;
        }
        x = (x << 4) | (uint32_t)h;
    }
    *v = x;
    return true;
}

static void reply1(slcan_dev_out *o, char c)
{
    o->reply[0] = c;
    o->reply_len = 1;
}

static void reply_text(slcan_dev_out *o, const char *s)
{
    uint8_t n = 0;
    while (n < SLCAN_DEV_MAX_REPLY - 1 && s[n] != '\0') {
        o->reply[n] = s[n];
        n++;
    }
    o->reply[n++] = CR;
    o->reply_len = n;
}

/* A frame line (t T r R) into o->frame; false if malformed. */
static bool parse_frame(const char *l, unsigned n, hal_can_frame *f)
{
    bool ext = l[0] == 'T' || l[0] == 'R';
    bool rtr = l[0] == 'r' || l[0] == 'R';
    unsigned id_len = ext ? 8u : 3u;
    uint32_t id, dlc;
    if (n < id_len + 2u || !hexn(&l[1], id_len, &id) || !hexn(&l[1 + id_len], 1, &dlc)) {
        return false;
    }
    if (id > (ext ? 0x1FFFFFFFu : 0x7FFu) || dlc > HAL_CAN_MAX_DLC) {
        return false;
    }
    unsigned want = id_len + 2u + (rtr ? 0u : 2u * dlc);
    if (n != want) {
        return false;
    }
    f->id = id;
    f->len = (uint8_t)dlc;
    f->flags = (uint8_t)((ext ? HAL_CAN_FLAG_EXT : 0u) | (rtr ? HAL_CAN_FLAG_RTR : 0u));
    for (unsigned i = 0; i < HAL_CAN_MAX_DLC; i++) {
        uint32_t b = 0;
        if (!rtr && i < dlc && !hexn(&l[id_len + 2u + 2u * i], 2, &b)) {
            return false;
        }
        f->data[i] = (uint8_t)b;
    }
    return true;
}

/* One complete line (n >= 1 characters, no CR): the reply in *o. */
static void run_line(slcan_dev *d, const char *l, unsigned n, slcan_dev_out *o)
{
    o->has_frame = false;
    o->stop_tick = false;
    o->set_inputs = false;
    reply1(o, BEL);
    switch (l[0]) {
    case 'S':
        if (n == 2 && l[1] >= '0' && l[1] <= '8' && d->mode == SLCAN_DEV_CLOSED &&
            (d->bus_bitrate == 0 || BITRATES[l[1] - '0'] == d->bus_bitrate)) {
            reply1(o, CR);
        }
        break;
    case 'O':
    case 'L':
        if (n == 1 && d->mode == SLCAN_DEV_CLOSED) {
            d->mode = l[0] == 'O' ? SLCAN_DEV_OPEN : SLCAN_DEV_LISTEN;
            reply1(o, CR);
        }
        break;
    case 'C':
        if (n == 1) {
            d->mode = SLCAN_DEV_CLOSED;
            reply1(o, CR);
        }
        break;
    case 'Z':
        if (n == 2 && l[1] == '0') {
            reply1(o, CR);
        }
        break;
    case 'V':
        if (n == 1) {
            reply_text(o, "V2001");
        }
        break;
    case 'N':
        if (n == 1) {
            reply_text(o, "NQEMU");
        }
        break;
    case '!': {
        uint32_t v;
        if (n == 2 && l[1] == 'T') {
            o->stop_tick = true;
            reply1(o, CR);
        } else if (n == 4 && l[1] == 'I' && hexn(&l[2], 2, &v) && v <= 0x1Fu) {
            o->set_inputs = true;
            o->inputs = (uint8_t)v;
            reply1(o, CR);
        }
        break;
    }
    case 'F':
        if (n == 1 && d->mode != SLCAN_DEV_CLOSED) {
            char t[4] = {'F', HEX[d->flags >> 4], HEX[d->flags & 15u], '\0'};
            reply_text(o, t);
            d->flags = 0;
        }
        break;
    case 't':
    case 'T':
    case 'r':
    case 'R':
        if (parse_frame(l, n, &o->frame) && d->mode == SLCAN_DEV_OPEN) {
            o->has_frame = true;
            o->reply[0] = (l[0] == 't' || l[0] == 'r') ? 'z' : 'Z';
            o->reply[1] = CR;
            o->reply_len = 2;
        }
        break;
    default: /* 's' (no BTR registers) and the unknown */
        break;
    }
}

bool slcan_dev_feed(slcan_dev *d, uint8_t byte, slcan_dev_out *out)
{
    if (byte == CR) {
        unsigned n = d->len;
        bool dropped = d->discarding;
        d->len = 0;
        d->discarding = false;
        if (dropped) {
            out->has_frame = false;
            reply1(out, BEL); /* one BEL for the whole over-long line */
            return true;
        }
        if (n == 0) {
            return false; /* an empty line: a host flushing, no reply */
        }
        run_line(d, d->line, n, out);
        return true;
    }
    if (d->discarding) {
        return false;
    }
    if (byte == LF && d->len == 0) {
        return false; /* CR LF line ends */
    }
    if (d->len >= SLCAN_DEV_MAX_LINE) {
        d->discarding = true;
        return false;
    }
    d->line[d->len++] = (char)byte;
    return false;
}

size_t slcan_dev_encode(const hal_can_frame *f, char out[SLCAN_DEV_FRAME_LINE])
{
    bool ext = (f->flags & HAL_CAN_FLAG_EXT) != 0;
    bool rtr = (f->flags & HAL_CAN_FLAG_RTR) != 0;
    if (f->len > HAL_CAN_MAX_DLC || (f->flags & ~(HAL_CAN_FLAG_EXT | HAL_CAN_FLAG_RTR)) ||
        f->id > (ext ? 0x1FFFFFFFu : 0x7FFu)) {
        return 0;
    }
    size_t n = 0;
    out[n++] = ext ? (rtr ? 'R' : 'T') : (rtr ? 'r' : 't');
    for (int shift = ext ? 28 : 8; shift >= 0; shift -= 4) {
        out[n++] = HEX[(f->id >> shift) & 15u];
    }
    out[n++] = (char)('0' + f->len);
    if (!rtr) {
        for (unsigned i = 0; i < f->len; i++) {
            out[n++] = HEX[f->data[i] >> 4];
            out[n++] = HEX[f->data[i] & 15u];
        }
    }
    out[n++] = CR;
    return n;
}
