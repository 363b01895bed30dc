/* update_load.h - the update file (firmware/boot/common/update_file.h,
 * build/BOARD/feeder.update) read and checked whole before feederctl
 * flash sends anything: its magic, its CRC-32, its table, each image's
 * header (parsed by the bootloader's own boot_header_parse: for the file's
 * board, linked for its slot, its length, header and body CRCs; format 2,
 * signed), and each image's signature (the bootloader's own check,
 * firmware/boot/common/image_sig.h) by the public key the image carries,
 * whose key id its header names. Which key the node takes is the node's
 * business: flash compares the key id with the node's before it sends. The
 * node checks everything again, with its own key. Host only. */
#ifndef FEEDERCTL_UPDATE_LOAD_H
#define FEEDERCTL_UPDATE_LOAD_H

#include <stdint.h>

#include "firmware/boot/common/update_file.h"
#include "hal/hal_image.h"

typedef struct {
    const uint8_t *data; /* the whole file (update_load's buffer) */
    uint32_t len;
    uint32_t board_id; /* HAL_IMAGE_BOARD_* */
    unsigned count;    /* images, 1..UPDATE_FILE_IMAGES */
    struct {
        uint32_t link_slot, offset, length, body_crc;
        uint32_t security_counter;
        uint8_t key_id[HAL_IMAGE_KEY_ID_BYTES];
        char version[HAL_IMAGE_VERSION_BYTES];
    } img[UPDATE_FILE_IMAGES];
} update_file;

/* path read and checked into *u. 0, or EXIT_USAGE with the reason
 * ("flash: 'FILE' is corrupted (its CRC-32 does not match)", ...). */
int update_load(const char *path, update_file *u);

/* The image of u linked for slot, or -1. */
int update_image_for(const update_file *u, unsigned slot);

#endif
