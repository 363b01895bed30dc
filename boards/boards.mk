# boards/boards.mk - the board images (included by the top-level Makefile).
#
#   make firmware BOARD=<board>         the image(s) into build/<board>/, with sizes
#   make flash BOARD=<board>            program it (the board's flasher, e.g. OpenOCD)
#   make flash BOARD=<board> VIA=...    over CAN instead: BOARD_FLASH_VIA (below)
#   make firmware-budget BOARD=<board>  flash/RAM budget, no heap, no floating point
#                                       (the application, and the bootloader if any)
#   make board-objs BOARD=<board>       compile the board's own sources only
#
# Each boards/<board>/board.mk adds its name to BOARDS and defines
#   BOARD_IMAGES_<board>   the files `make firmware` builds
#   BOARD_ELF_<board>      the ELF the budget is checked on
#   BOARD_OBJS_<board>     the board's objects (without the firmware)
#   BOARD_FLASH_<board>    the command that programs the board
#   BOARD_FLASH_FILE_<board>  the file it programs (make firmware names it last)
#   BOARD_BUDGET_<board>   "FLASH_MAX RAM_MAX" in bytes
#   BOARD_BOOT_ELF_<board>, BOARD_BOOT_BUDGET_<board>   the bootloader's (optional)
#   BOARD_SIGNS_<board>    non-empty if its images are signed (the build then
#                          says with which key: mkimage.mk's signing-note)

# The bare-metal toolchain (Debian: gcc-arm-none-eabi, binutils-arm-none-eabi).
ARM_PREFIX ?= arm-none-eabi-
ARM_CC := $(ARM_PREFIX)gcc
ARM_OBJCOPY := $(ARM_PREFIX)objcopy
ARM_SIZE := $(ARM_PREFIX)size

# Cortex-M4, soft-float: the FPU stays off and any floating point would show
# up as __aeabi_f*/__aeabi_d* calls (which the budget check refuses).
ARM_CORTEX_M4 := -mcpu=cortex-m4 -mthumb -mfloat-abi=soft

# The optimisation of an application image, chosen by folder, so no list of
# files can drift: the code the control tick runs (firmware/tick/ and a
# board's tick/ folder: its tick interrupt, sample and duty drivers) with
# FW_OPT, everything else with FW_OPT and then FW_SIZE_OPT (which wins).
# FW_OPT is the link's too. -O2 for the tick because its time is what the
# period has to hold; with link-time optimisation the tick's modules inline
# into control_tick, and without the pre-RA scheduler GCC keeps the modes'
# multiply chains in registers (about 15 % fewer instructions together).
# -Os for the rest: the image and its header fit the 64 KiB budget with room.
# bench-cm4 counts control_tick built by the same rule.
FW_OPT ?= -O2 -fno-schedule-insns -flto
FW_SIZE_OPT ?= -Os
FW_TICK_PATHS := firmware/tick/%
# $(call fw_is_tick,SOURCE): non-empty for the tick's code (FW_TICK_PATHS, a
# tick/ folder under boards/); $(call fw_opt,SOURCE): its optimisation flags
fw_is_tick = $(or $(filter $(FW_TICK_PATHS),$(1)),$(and $(filter boards/%,$(1)),$(findstring /tick/,$(1))))
fw_opt = $(FW_OPT) $(if $(call fw_is_tick,$(1)),,$(FW_SIZE_OPT))

BOARDS :=
include boards/stm32f4/family.mk
include $(sort $(wildcard boards/*/board.mk))

include tests/boards/boards-tests.mk

.PHONY: firmware flash firmware-budget board-objs

# Fails (listing the boards) unless BOARD names one of them.
define board_check
@if [ -z "$(BOARD)" ] || [ -z "$(filter $(BOARD),$(BOARDS))" ]; then \
    echo "make $@: BOARD=$(if $(BOARD),$(BOARD) is not a board,... is missing); boards: $(BOARDS)" >&2; \
    exit 2; \
fi
endef

firmware: $(if $(BOARD_SIGNS_$(BOARD)),signing-note) $(BOARD_IMAGES_$(BOARD))
	$(board_check)
	$(if $(BOARD_FLASH_FILE_$(BOARD)),@echo "make firmware: to flash: $(BOARD_FLASH_FILE_$(BOARD)) (make flash BOARD=$(BOARD))")

# make flash BOARD=B VIA=can:socketcan:can0 (or an SLCAN transport): over
# the bus with feederctl flash, the update file. BOARD_FLASH_VIA is the
# update-app side's hook (its command, with $(VIA) and the file); until it
# is set, VIA= is refused rather than silently flashing over OpenOCD.
BOARD_FLASH_VIA ?=
flash: $(if $(BOARD_SIGNS_$(BOARD)),signing-note) $(BOARD_IMAGES_$(BOARD))
	$(board_check)
ifeq ($(VIA),)
	$(BOARD_FLASH_$(BOARD))
else
	$(if $(BOARD_FLASH_VIA),$(BOARD_FLASH_VIA),@echo "make flash VIA=$(VIA): no over-CAN flasher (BOARD_FLASH_VIA) in this tree" >&2; exit 2)
endif

firmware-budget: $(BOARD_ELF_$(BOARD)) $(BOARD_BOOT_ELF_$(BOARD)) boards/check-budget.sh
	$(board_check)
	ARM_PREFIX=$(ARM_PREFIX) sh boards/check-budget.sh $(BOARD_ELF_$(BOARD)) $(BOARD_BUDGET_$(BOARD))
	$(if $(BOARD_BOOT_ELF_$(BOARD)),ARM_PREFIX=$(ARM_PREFIX) sh boards/check-budget.sh $(BOARD_BOOT_ELF_$(BOARD)) $(BOARD_BOOT_BUDGET_$(BOARD)))

board-objs: $(BOARD_OBJS_$(BOARD))
	$(board_check)
