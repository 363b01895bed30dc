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

# The variants the bootloader and update tests flash, each built once by
# the board's own rules into its own directory (after the default build:
# they share the generated coefficients; a rebuild only when the tree
# changed, as for any target): test_qemu_boot.py's image that hangs before
# its own watchdog start (its -D only into firmware/app.c, the one source
# that reads it: the board's other objects are shared), test_qemu_update.sh's 9.9.0 (its bootloader and
# factory image, security counter 1), 9.9.2 and 9.9.4 (counter 2); its
# counter-1 image is 9.9.2's signed again (mkimage resign --counter 1), not
# a build. The scripts build a missing one themselves when run alone.
QEMU_VARIANT_MAKE = $(MAKE) --no-print-directory BOARD=$(QNP2) FW_OUT=$(1) VERSION=$(2) SECURITY_COUNTER=$(3) $(4) >/dev/null
# one target each, so that make -j builds them side by side (each sub-make
# on the jobserver)
.PHONY: qemu-variants qemu-variant-wdg qemu-variant-s990 qemu-variant-s992 qemu-variant-s994
qemu-variants: qemu-variant-wdg qemu-variant-s990 qemu-variant-s992 qemu-variant-s994
qemu-variant-wdg: $(QEMU_IMAGES)
	+@$(call QEMU_VARIANT_MAKE,$(BUILD)/qemu-wdg,0.0.1-wdg,0,FW_EXTRA_CFLAGS=-DFW_TEST_STALL_BEFORE_WATCHDOG FW_EXTRA_SRC=firmware/app.c $(BUILD)/qemu-wdg/feeder-b.bin)
qemu-variant-s990: $(QEMU_IMAGES)
	+@$(call QEMU_VARIANT_MAKE,$(BUILD)/qemu-s990,9.9.0,1,$(BUILD)/qemu-s990/boot.elf $(BUILD)/qemu-s990/feeder-factory.bin $(BUILD)/qemu-s990/feeder.update)
qemu-variant-s992: $(QEMU_IMAGES)
	+@$(call QEMU_VARIANT_MAKE,$(BUILD)/qemu-s992,9.9.2,2,$(BUILD)/qemu-s992/feeder.update $(BUILD)/qemu-s992/feeder-b.bin $(BUILD)/qemu-s992/feeder.bin)
qemu-variant-s994: $(QEMU_IMAGES)
	+@$(call QEMU_VARIANT_MAKE,$(BUILD)/qemu-s994,9.9.4,2,$(BUILD)/qemu-s994/feeder.update)
test-programs: qemu-variants
