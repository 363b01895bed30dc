# tests/boot/: the bootloader's portable core (firmware/boot/) on the host.
#
#   test_boot_image    cmocka: a slot's state from its bytes, the boot
#                      decision over every pair of slot states, the update
#                      target, 10 000 random bit flips
#   test_boot_transfer firmware/proto/transfer.c linked without the application (a
#                      fake clock and may-write gate) into the update writer
#   test_update_writer cmocka: the update writer on a fake flash (programming
#                      only clears bits): a cut after each word leaves a
#                      bootable image, never a runnable partial one; the
#                      key id, the security counter and the signature
#   test_sec_counter   cmocka: the minimum security counter's record under
#                      power cuts
#   test_boot_core     cmocka: the bootloader's core on a fake board: the
#                      signature before every start, the watchdog before the
#                      jump, the counter raised from a confirmed image

BOOT_CORE_SRC := firmware/boot/common/image.c firmware/boot/common/update_writer.c firmware/boot/common/image_sig.c \
                 firmware/boot/common/sec_counter.c firmware/base/crc32.c firmware/base/sha512.c firmware/base/ed25519.c \
                 host-sim/hal/fw_assert_host.c
BOOT_CORE_HOST_OBJ := $(BOOT_CORE_SRC:%.c=$(HOST)/obj/%.o)
BOOT_TEST_BIN := $(TEST_BIN)/boot

$(BOOT_TEST_BIN)/test_boot_image: $(HOST)/obj/tests/boot/test_boot_image.o $(BOOT_CORE_HOST_OBJ)
	@mkdir -p $(@D)
	$(HOST_CC) $^ -lcmocka -lcrypto -o $@

TEST_PROGRAMS += $(BOOT_TEST_BIN)/test_boot_image

$(BOOT_TEST_BIN)/test_update_writer: $(HOST)/obj/tests/boot/test_update_writer.o $(BOOT_CORE_HOST_OBJ)
	@mkdir -p $(@D)
	$(HOST_CC) $^ -lcmocka -lcrypto -o $@

TEST_PROGRAMS += $(BOOT_TEST_BIN)/test_update_writer

$(BOOT_TEST_BIN)/test_sec_counter: $(HOST)/obj/tests/boot/test_sec_counter.o $(HOST)/obj/firmware/boot/common/sec_counter.o
	@mkdir -p $(@D)
	$(HOST_CC) $^ -lcmocka -o $@

TEST_PROGRAMS += $(BOOT_TEST_BIN)/test_sec_counter

$(BOOT_TEST_BIN)/test_boot_core: $(HOST)/obj/tests/boot/test_boot_core.o $(HOST)/obj/firmware/boot/core/boot_core.o \
                                 $(FW_PROTO_CODEC_SRC:%.c=$(HOST)/obj/%.o) $(HOST)/obj/firmware/proto/transfer.o \
                                 $(BOOT_CORE_HOST_OBJ)
	@mkdir -p $(@D)
	$(HOST_CC) $^ -lcmocka -lcrypto -o $@

TEST_PROGRAMS += $(BOOT_TEST_BIN)/test_boot_core

$(BOOT_TEST_BIN)/test_boot_transfer: $(HOST)/obj/tests/boot/test_boot_transfer.o $(HOST)/obj/firmware/proto/transfer.o \
                                     $(BOOT_CORE_HOST_OBJ)
	@mkdir -p $(@D)
	$(HOST_CC) $^ -lcmocka -lcrypto -o $@

TEST_PROGRAMS += $(BOOT_TEST_BIN)/test_boot_transfer

# libFuzzer: the bootloader's frame handler (tests/protocol/fuzz_boot.c),
# built with clang; tests/protocol/fuzz-boot.sh (make test: short; make
# fuzz-boot FUZZ_SECONDS=N, part of make fuzz).
FUZZ_BOOT := $(HOST)/fuzz/fuzz_boot
FUZZ_BOOT_SRC := tests/protocol/fuzz_boot.c firmware/boot/core/boot_core.c $(FW_PROTO_CODEC_SRC) \
                 firmware/proto/transfer.c $(BOOT_CORE_SRC)
# (its objects: tests/tests.mk's FUZZ_OBJ rule, shared with fuzz_protocol)
$(FUZZ_BOOT): $(FUZZ_BOOT_SRC:%.c=$(FUZZ_OBJ)/%.o)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_LDFLAGS) $^ -lcrypto -o $@

.PHONY: fuzz-boot
fuzz-boot: $(FUZZ_BOOT)
	tests/protocol/fuzz-boot.sh --seconds $(FUZZ_SECONDS)
FUZZ_TARGETS += fuzz-boot
fuzz: fuzz-boot
TEST_SCRIPTS += tests/protocol/fuzz-boot.sh
test-programs: $(FUZZ_BOOT)

# make bench: the bootloaders' sizes and the time to verify a slot
# (tests/boot/bench_boot.py, Unicorn as bench-cm4).
.PHONY: bench-boot
bench-boot: $(BUILD)/stm32f405-feeder/boot.elf $(BUILD)/stm32f405-feeder/feeder-factory.bin \
            $(BUILD)/qemu-netduinoplus2/boot.elf
	/usr/bin/python3 tests/boot/bench_boot.py $(BUILD)
BENCH_TARGETS += bench-boot
