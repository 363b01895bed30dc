# boards/bench-cm4/board.mk - a Cortex-M4 build whose HAL is plain memory,
# for counting the control tick's instructions under Unicorn (make bench).
#
#   make firmware BOARD=bench-cm4     build/bench-cm4/feeder.elf, .bin, .hex
#   make bench-cm4                    the instruction counts (run_bench.py)

BCM4 := bench-cm4
BCM4_DIR := boards/bench-cm4
BCM4_OUT := $(BUILD)/$(BCM4)
BCM4_ELF := $(BCM4_OUT)/feeder.elf
BCM4_GEN := $(BCM4_OUT)/gen/feeder_coeffs.h

BCM4_BOARD_SRC := $(BCM4_DIR)/hal_bench.c $(BCM4_DIR)/hal_image.c $(BCM4_DIR)/bench.c boards/stm32f4/libc_mem.c
BCM4_BOARD_OBJ := $(BCM4_BOARD_SRC:%.c=$(BCM4_OUT)/obj/%.o)
BCM4_FW_OBJ := $(FIRMWARE_LIB_SRC:%.c=$(BCM4_OUT)/obj/%.o)
# The tick's code with the boards' flags for it (boards.mk's FW_OPT), so the
# counts are its counts. Unlike a board image, everything here is built with
# FW_OPT, the code outside the tick too: the count depends on where the
# linker puts the tick's state among the other modules' variables (offsets
# that fit an instruction's immediate or not), and built -Os the rest moves
# this board's 2 KiB memory NVM in front of the tick's context, one
# instruction more on the worst tick (401). The figures stay comparable
# with every earlier one.
BCM4_CFLAGS := $(ARM_CORTEX_M4) -std=c11 -ffreestanding $(WARN) -DFW_ASSERT_FILE=0 $(FW_OPT) -g \
               -ffunction-sections -fdata-sections -MMD -MP
BCM4_CPPFLAGS := -I. -I$(BCM4_OUT)/gen

$(BCM4_OUT)/obj/%.o: %.c $(BCM4_OUT)/flags.stamp
	@mkdir -p $(@D)
	$(ARM_CC) $(BCM4_CFLAGS) $(call stm32f4_nolto,$<) $(BCM4_CPPFLAGS) -c $< -o $@
$(BCM4_FW_OBJ) $(BCM4_BOARD_OBJ): | $(BCM4_GEN)
$(eval $(call flags_stamp,$(BCM4_OUT)/flags.stamp,$(BCM4_CFLAGS) $(BCM4_CPPFLAGS)))

# No vector table or start-up: the runner calls the entry points directly.
$(BCM4_ELF): $(BCM4_BOARD_OBJ) $(BCM4_FW_OBJ) $(BCM4_DIR)/link.ld
	$(ARM_CC) $(ARM_CORTEX_M4) $(FW_OPT) -nostartfiles -nostdlib -Wl,--gc-sections -T$(BCM4_DIR)/link.ld \
	    -Wl,--undefined=bench_setup -Wl,--undefined=control_tick -Wl,--undefined=bench_poll \
	    -Wl,--undefined=bench_set_drive $(BCM4_BOARD_OBJ) $(BCM4_FW_OBJ) -lgcc -o $@
	$(ARM_SIZE) $@
$(BCM4_OUT)/feeder.bin: $(BCM4_ELF)
	$(ARM_OBJCOPY) -O binary $< $@
$(BCM4_OUT)/feeder.hex: $(BCM4_ELF)
	$(ARM_OBJCOPY) -O ihex $< $@

.PHONY: bench-cm4
bench-cm4: $(BCM4_ELF)
	/usr/bin/python3 $(BCM4_DIR)/run_bench.py $(BCM4_ELF)

BOARDS += $(BCM4)
BOARD_IMAGES_$(BCM4) := $(BCM4_ELF) $(BCM4_OUT)/feeder.bin $(BCM4_OUT)/feeder.hex
BOARD_ELF_$(BCM4) := $(BCM4_ELF)
BOARD_OBJS_$(BCM4) := $(BCM4_BOARD_OBJ)
BOARD_FLASH_$(BCM4) := @echo "bench-cm4 is not a board to flash: it runs under emulation (make bench)"; exit 2
BOARD_BUDGET_$(BCM4) := 1048576 131072
