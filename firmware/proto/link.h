/* link.h - this node's transmit side: its node id and the frames it
 * sends, encoded by the codec (protocol.h) and queued with hal_can_send.
 * One for the image (the application and the bootloader each have their
 * own). A frame the queue refuses, or a message the codec refuses, is
 * dropped and counted (Diag and protocol_stats report it); nothing waits.
 *
 * BACKGROUND (INIT for proto_link_init); no allocation. */
#ifndef FW_LINK_H
#define FW_LINK_H

#include <stdint.h>

#include "firmware/proto/protocol.h"

/* INIT: send as node (1..63); the drop count from zero. */
void proto_link_init(uint8_t node);

/* BACKGROUND: send as node (1..63) from now on (a node renumbered by
 * NodeAssign); the drop count goes on. */
void proto_link_set_node(uint8_t node);

/* BACKGROUND: sends *m from this node (m->node is set here). */
void proto_link_send(proto_msg *m);

/* Any: the node id in use (from the last proto_link_init). */
uint8_t proto_link_node(void);

/* BACKGROUND: messages dropped since proto_link_init (the queue full or
 * stopped, or a message the codec can not encode). */
uint32_t proto_link_dropped(void);

#endif
