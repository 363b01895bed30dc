/* slots.ld - the stm32f405-feeder's application slots
 * (hal_image.h): flash sectors 5 and 6; and the minimum security
 * counter's record (firmware/boot/common/sec_counter.h): sector 7, never
 * erased by the firmware (a debugger's mass erase clears it). Included by
 * the application's script (feeder.ld) and the bootloader's
 * (boot/boot.ld), so both see one layout; the C code takes the symbols. */
IMAGE_SLOT_A = 0x08020000;     /* sector 5 */
IMAGE_SLOT_B = 0x08040000;     /* sector 6 */
IMAGE_SLOT_SIZE = 128K;
__image_slot_a = IMAGE_SLOT_A;
__image_slot_b = IMAGE_SLOT_B;
__image_slot_a_size = IMAGE_SLOT_SIZE;
__image_slot_b_size = IMAGE_SLOT_SIZE;
__sec_counter = 0x08060000;    /* sector 7 */
__sec_counter_size = 128K;
