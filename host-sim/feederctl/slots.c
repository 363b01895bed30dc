/* slots.c - see slots.h. */
#include "host-sim/feederctl/slots.h"

#include <stdio.h>

#include "hal/hal_image.h"
#include "host-sim/feederctl/wire_names.h"

static int slot_with(const proto_info p[PROTO_INFO_PAGES], unsigned flag)
{
    for (unsigned k = 0; k < HAL_IMAGE_SLOTS; k++) {
        if (p[PROTO_INFO_SLOT_A + k].p.slot.flags & flag) {
            return (int)k;
        }
    }
    return -1;
}

int slots_running(const proto_info p[PROTO_INFO_PAGES])
{
    return slot_with(p, PROTO_SLOT_RUNNING);
}

int slots_target(const proto_info p[PROTO_INFO_PAGES])
{
    return slot_with(p, PROTO_SLOT_TARGET);
}

unsigned slots_state(const proto_info p[PROTO_INFO_PAGES], unsigned slot)
{
    return p[PROTO_INFO_SLOT_A + slot].p.slot.flags & PROTO_SLOT_STATE_MASK;
}

void slots_version(const proto_info p[PROTO_INFO_PAGES], unsigned slot, char out[OUT_TEXT_MAX])
{
    unsigned a = slot ? PROTO_INFO_SLOT_B_VER_A : PROTO_INFO_SLOT_A_VER_A;
    out_info_text(&p[a], &p[a + 1], out);
}

int slots_key(const proto_info p[PROTO_INFO_PAGES], uint8_t id[HAL_IMAGE_KEY_ID_BYTES], uint32_t *counter)
{
    const proto_info *k = &p[PROTO_INFO_KEY], *s = &p[PROTO_INFO_SECURITY];
    if (p[PROTO_INFO_IDENTITY].p.identity.pages <= PROTO_INFO_SECURITY || k->page != PROTO_INFO_KEY ||
        s->page != PROTO_INFO_SECURITY) {
        return -1;
    }
    for (unsigned i = 0; i < PROTO_INFO_KEY_BYTES; i++) {
        id[i] = k->p.key.id[i];
    }
    id[PROTO_INFO_KEY_BYTES] = s->p.security.id_last;
    *counter = s->p.security.min_counter;
    return (s->p.security.flags & PROTO_SEC_KEY) ? 1 : 0;
}

void slots_key_hex(const uint8_t id[HAL_IMAGE_KEY_ID_BYTES], char out[2 * HAL_IMAGE_KEY_ID_BYTES + 1])
{
    for (unsigned i = 0; i < HAL_IMAGE_KEY_ID_BYTES; i++) {
        snprintf(out + (size_t)2 * i, 3, "%02x", id[i]);
    }
}

void slots_print_text(unsigned node, const proto_info p[PROTO_INFO_PAGES])
{
    uint8_t id[HAL_IMAGE_KEY_ID_BYTES];
    uint32_t ctr = 0;
    int key = slots_key(p, id, &ctr);
    if (key > 0) {
        char hex[2 * HAL_IMAGE_KEY_ID_BYTES + 1];
        slots_key_hex(id, hex);
        printf("node %u: key id %s, security counter %lu\n", node, hex, (unsigned long)ctr);
    } else if (key == 0) {
        printf("node %u: no signing key (every update is refused), security counter %lu\n", node, (unsigned long)ctr);
    }
    for (unsigned k = 0; k < HAL_IMAGE_SLOTS; k++) {
        const proto_info *sp = &p[PROTO_INFO_SLOT_A + k];
        unsigned fl = sp->p.slot.flags;
        char ver[OUT_TEXT_MAX];
        slots_version(p, k, ver);
        printf("node %u: slot %c: %s", node, 'A' + k, wire_slot_state(fl & PROTO_SLOT_STATE_MASK));
        if ((fl & PROTO_SLOT_STATE_MASK) != HAL_IMAGE_EMPTY) {
            printf(", version %s, CRC 0x%08lX, commit %u", *ver ? ver : "?", (unsigned long)sp->p.slot.body_crc,
                   sp->p.slot.commit);
        }
        printf("%s%s%s\n", fl & PROTO_SLOT_RUNNING ? ", running" : "", fl & PROTO_SLOT_TARGET ? ", update target" : "",
               fl & PROTO_SLOT_WRITABLE ? "" : ", read-only");
    }
}

void slots_print_json(json_out *j, const proto_info p[PROTO_INFO_PAGES])
{
    const proto_info *id = &p[PROTO_INFO_IDENTITY];
    int run = slots_running(p);
    json_uint(j, "board_id", id->p.identity.board_id);
    json_str(j, "mode", id->p.identity.mode != PROTO_MODE_APPLICATION ? "bootloader" : "application");
    uint8_t kid[HAL_IMAGE_KEY_ID_BYTES];
    uint32_t ctr = 0;
    int key = slots_key(p, kid, &ctr);
    if (key > 0) {
        char hex[2 * HAL_IMAGE_KEY_ID_BYTES + 1];
        slots_key_hex(kid, hex);
        json_str(j, "key_id", hex);
    } else {
        json_null(j, "key_id");
    }
    if (key >= 0) {
        json_uint(j, "security_counter", ctr);
    } else {
        json_null(j, "security_counter");
    }
    if (run < 0) {
        json_null(j, "active_slot");
    } else {
        char name[2] = {(char)('A' + run), '\0'};
        json_str(j, "active_slot", name);
    }
    json_array(j, "slots");
    for (unsigned k = 0; k < HAL_IMAGE_SLOTS; k++) {
        const proto_info *sp = &p[PROTO_INFO_SLOT_A + k];
        unsigned fl = sp->p.slot.flags;
        char ver[OUT_TEXT_MAX], name[2] = {(char)('A' + k), '\0'};
        slots_version(p, k, ver);
        json_object(j, NULL);
        json_str(j, "slot", name);
        json_str(j, "version", ver);
        json_uint(j, "crc", sp->p.slot.body_crc);
        json_str(j, "state", wire_slot_state(fl & PROTO_SLOT_STATE_MASK));
        json_uint(j, "commit", sp->p.slot.commit);
        json_bool(j, "running", fl & PROTO_SLOT_RUNNING);
        json_bool(j, "writable", fl & PROTO_SLOT_WRITABLE);
        json_bool(j, "target", fl & PROTO_SLOT_TARGET);
        json_end(j);
    }
    json_end(j);
}
