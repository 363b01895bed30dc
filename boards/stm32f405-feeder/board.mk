# boards/stm32f405-feeder/board.mk - the reference controller board.
#
#   make firmware BOARD=stm32f405-feeder
#       build/stm32f405-feeder/feeder.elf, .bin, .hex (+ .map), sizes printed
#   make flash BOARD=stm32f405-feeder
#       OpenOCD through an ST-Link: program, verify, reset
#
# The image is this board's sources, boards/stm32f4-common/ and the portable
# firmware: $(FIRMWARE_SRC) from firmware/firmware.mk (included before this
# file), with its generated header ($(FIRMWARE_GEN_DEPS), on the include
# path through $(FIRMWARE_CPPFLAGS); both set when BOARD is given).

F405 := stm32f405-feeder
F405_DIR := boards/stm32f405-feeder
F405_COMMON := boards/stm32f4-common
F405_OUT := $(BUILD)/$(F405)
F405_ELF := $(F405_OUT)/feeder.elf
F405_MAP := $(F405_OUT)/feeder.map

F405_COMMON_SRC := $(addprefix $(F405_COMMON)/, startup.c fault.c reset_cause.c core.c clock.c \
                   poll.c flash.c nvm.c cset_nvm.c iwdg.c watchdog.c timebase.c gpio.c libc_mem.c)
F405_BOARD_SRC := $(F405_COMMON_SRC) $(addprefix $(F405_DIR)/, hal_board.c pins.c hal_tick.c \
                  hal_adc.c hal_can.c bridge_pwm.c adc_inj.c bxcan.c bxcan_timing.c bxcan_filter.c \
                  hal_image.c) boards/boot/image.c
F405_BOARD_OBJ := $(F405_BOARD_SRC:%.c=$(F405_OUT)/obj/%.o)
F405_FW_OBJ := $(FIRMWARE_SRC:%.c=$(F405_OUT)/obj/%.o)

# -O2 rather than -Os: the control tick runs 20..50 thousand times a second
# and its time is what the period has to hold; -O2 is a few KiB larger,
# well within the 48 KiB budget (see the README for both figures). With
# link-time optimisation the tick's modules inline into control_tick, and
# without the pre-RA scheduler GCC keeps the modes' multiply chains in
# registers: together about 15 % fewer instructions per tick. bench-cm4
# builds with the same flags, so its counts are this board's.
F405_OPT ?= -O2 -fno-schedule-insns -flto
F405_CFLAGS := $(ARM_CORTEX_M4) -std=c11 -ffreestanding $(WARN) $(FW_VERSION_DEF) $(F405_OPT) -g \
               -ffunction-sections -fdata-sections -fstack-usage -MMD -MP
F405_CPPFLAGS := -Ihal -I$(F405_COMMON) -I$(F405_DIR) $(FIRMWARE_CPPFLAGS)
# No C library and no start files: start-up, memcpy & co are ours; libgcc
# only for integer helpers (no heap: nothing defines _sbrk).
F405_LDFLAGS := $(ARM_CORTEX_M4) $(F405_OPT) -nostartfiles -nostdlib -Wl,--gc-sections -Wl,--fatal-warnings \
                -Wl,--print-memory-usage -Wl,-Map=$(F405_MAP) -L$(F405_COMMON) -T$(F405_DIR)/feeder.ld
F405_LDLIBS := -lgcc
F405_LDSCRIPTS := $(F405_DIR)/feeder.ld $(F405_COMMON)/stm32f405xg-memory.ld $(F405_COMMON)/sections.ld

# GCC turns byte loops into calls to memcpy/memset; not in those two. They
# stay out of link-time optimisation too: the compiler would recognise
# memcpy's own loop, and the reset handler runs before .data exists.
$(F405_OUT)/obj/$(F405_COMMON)/libc_mem.o $(F405_OUT)/obj/$(F405_COMMON)/startup.o: \
    F405_CFLAGS += -fno-tree-loop-distribute-patterns -fno-lto

# Issue 10: the application must leave room for its 512-byte header block
# within the 48 KiB budget. The modules the control tick never runs
# (commands, storage, the transfer and the update, the 1 ms BACKGROUND
# work, the board's set-up and drivers outside the tick) are compiled for
# size; the tick's own (control, drive, observer, transport, supervisor,
# sensor_check; the board's ADC, PWM, tick and core) keep F405_OPT, so the
# tick's code is what bench-cm4 counts. Figures: the README.
F405_SIZE_SRC := $(addprefix firmware/, protocol.c config.c config_store.c coeff_set.c coeff_store.c \
                 transfer.c update.c crc32.c sweep.c resonance.c regulator.c app.c coeffs.c main.c) \
                 $(addprefix $(F405_COMMON)/, fault.c reset_cause.c clock.c poll.c flash.c nvm.c cset_nvm.c \
                 iwdg.c watchdog.c gpio.c) \
                 $(addprefix $(F405_DIR)/, hal_board.c pins.c hal_can.c bxcan.c bxcan_timing.c bxcan_filter.c \
                 hal_image.c) boards/boot/image.c
F405_SIZE_OPT ?= -Os
$(F405_SIZE_SRC:%.c=$(F405_OUT)/obj/%.o): F405_CFLAGS += $(F405_SIZE_OPT)

$(F405_OUT)/obj/%.o: %.c
	@mkdir -p $(@D)
	$(ARM_CC) $(F405_CFLAGS) $(F405_CPPFLAGS) -c $< -o $@

# The firmware includes the generated coefficients header.
$(F405_FW_OBJ): | $(FIRMWARE_GEN_DEPS)

$(F405_ELF): $(F405_BOARD_OBJ) $(F405_FW_OBJ) $(F405_LDSCRIPTS)
	$(if $(FIRMWARE_SRC),,$(error $@ needs the firmware: FIRMWARE_SRC is empty (firmware/firmware.mk)))
	$(ARM_CC) $(F405_LDFLAGS) $(F405_BOARD_OBJ) $(F405_FW_OBJ) $(F405_LDLIBS) -o $@
	$(ARM_SIZE) $@

# The .bin spans 0x08000000 up to the end of the image, so it covers the
# configuration sectors 1-2 with 0xFF: writing it at 0x08000000 erases the
# stored configuration. The .elf and .hex hold only sectors 0 and 3+.
$(F405_OUT)/feeder.bin: $(F405_ELF)
	$(ARM_OBJCOPY) -O binary --gap-fill 0xff $< $@

$(F405_OUT)/feeder.hex: $(F405_ELF)
	$(ARM_OBJCOPY) -O ihex $< $@

BOARDS += $(F405)
BOARD_IMAGES_$(F405) := $(F405_ELF) $(F405_OUT)/feeder.bin $(F405_OUT)/feeder.hex
BOARD_ELF_$(F405) := $(F405_ELF)
BOARD_OBJS_$(F405) := $(F405_BOARD_OBJ)
BOARD_BUDGET_$(F405) := 49152 16384
# OpenOCD's stock scripts (Debian: /usr/share/openocd/scripts/); the ELF
# programs only the sectors it occupies (0 and 3+), leaving the
# configuration in sectors 1-2 alone.
BOARD_FLASH_$(F405) := openocd -f interface/stlink.cfg -f target/stm32f4x.cfg \
                       -c "program $(F405_ELF) verify reset exit"
