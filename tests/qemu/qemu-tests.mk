# tests/qemu/qemu-tests.mk - the QEMU board's tests (included by
# boards/qemu-netduinoplus2/board.mk, after the board's variables):
# tests/qemu/test_slcan_dev (host), test_qemu_e2e.py, test_qemu_coeffs.sh,
# test_qemu_boot.py (the bootloader), test_qemu_update.sh, test_qemu_io.py (the
# digital inputs' stand-in over SLCAN, the ready output).

# The device-side SLCAN codec on the host (pure C), and the end-to-end run
# under QEMU (needs the image and host-sim, so they are built by
# test-programs).
QNP2_TEST_BIN := $(HOST)/tests/qemu
QNP2_SLCAN_TEST := $(QNP2_TEST_BIN)/test_slcan_dev
$(QNP2_SLCAN_TEST): tests/qemu/test_slcan_dev.c $(QNP2_DIR)/slcan_dev.c $(QNP2_DIR)/slcan_dev.h hal/hal_can.h
	@mkdir -p $(@D)
	$(HOST_CC) $(filter-out -MMD -MP,$(HOST_CFLAGS)) $(filter %.c,$^) -o $@

TEST_PROGRAMS += $(QNP2_SLCAN_TEST)
TEST_SCRIPTS += tests/qemu/test_qemu_e2e.py tests/qemu/test_qemu_coeffs.sh tests/qemu/test_qemu_boot.py \
                tests/qemu/test_qemu_update.sh tests/qemu/test_qemu_io.py
# The end-to-end test's inputs, built before the tests start.
test-programs: $(QNP2_SLCAN_TEST) $(QNP2_ELF) $(QEMU_IMAGES) $(QNP2_OUT)/feeder-b.bin $(HOST)/host-sim $(HOST)/feederctl $(FEEDER_MODEL)
