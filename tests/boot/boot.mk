# tests/boot/: the bootloader's portable core (boards/boot/) on the host.
#
#   test_boot_image    cmocka: a slot's state from its bytes, the boot
#                      decision over every pair of slot states, the update
#                      target, 10 000 random bit flips
#   test_update_writer cmocka: the update writer on a fake flash (programming
#                      only clears bits): a cut after each word leaves a
#                      bootable image, never a runnable partial one

BOOT_CORE_SRC := boards/boot/image.c boards/boot/update_writer.c firmware/crc32.c
BOOT_CORE_HOST_OBJ := $(BOOT_CORE_SRC:%.c=$(HOST)/obj/%.o)
BOOT_TEST_BIN := $(TEST_BIN)/boot

$(BOOT_TEST_BIN)/test_boot_image: $(HOST)/obj/tests/boot/test_boot_image.o $(BOOT_CORE_HOST_OBJ)
	@mkdir -p $(@D)
	$(HOST_CC) $^ -lcmocka -o $@

TEST_PROGRAMS += $(BOOT_TEST_BIN)/test_boot_image

$(BOOT_TEST_BIN)/test_update_writer: $(HOST)/obj/tests/boot/test_update_writer.o $(BOOT_CORE_HOST_OBJ)
	@mkdir -p $(@D)
	$(HOST_CC) $^ -lcmocka -o $@

TEST_PROGRAMS += $(BOOT_TEST_BIN)/test_update_writer
