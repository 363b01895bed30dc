# boards/boards.mk - the board images (included by the top-level Makefile).
#
#   make firmware BOARD=<board>         the image(s) into build/<board>/, with sizes
#   make flash BOARD=<board>            program it (the board's flasher, e.g. OpenOCD)
#   make flash BOARD=<board> VIA=can:socketcan:can0   over CAN (feederctl flash, issue 10)
#   make firmware-budget BOARD=<board>  flash/RAM budget, no heap, no floating point
#   make board-objs BOARD=<board>       compile the board's own sources only
#
# Each boards/<board>/board.mk adds its name to BOARDS and defines
#   BOARD_IMAGES_<board>   the files `make firmware` builds
#   BOARD_ELF_<board>      the ELF the budget is checked on
#   BOARD_OBJS_<board>     the board's objects (without the firmware)
#   BOARD_FLASH_<board>    the command that programs the board
#   BOARD_BUDGET_<board>   "FLASH_MAX RAM_MAX" in bytes

# The bare-metal toolchain (Debian: gcc-arm-none-eabi, binutils-arm-none-eabi).
ARM_PREFIX ?= arm-none-eabi-
ARM_CC := $(ARM_PREFIX)gcc
ARM_OBJCOPY := $(ARM_PREFIX)objcopy
ARM_SIZE := $(ARM_PREFIX)size

# Cortex-M4, soft-float: the FPU stays off and any floating point would show
# up as __aeabi_f*/__aeabi_d* calls (which the budget check refuses).
ARM_CORTEX_M4 := -mcpu=cortex-m4 -mthumb -mfloat-abi=soft

BOARDS :=
include $(sort $(wildcard boards/*/board.mk))

-include tests/boards/boards-tests.mk

.PHONY: firmware flash firmware-budget board-objs

# Fails (listing the boards) unless BOARD names one of them.
define board_check
@if [ -z "$(BOARD)" ] || [ -z "$(filter $(BOARD),$(BOARDS))" ]; then \
    echo "make $@: BOARD=$(if $(BOARD),$(BOARD) is not a board,... is missing); boards: $(BOARDS)" >&2; \
    exit 2; \
fi
endef

firmware: $(BOARD_IMAGES_$(BOARD))
	$(board_check)

# issue 10: VIA=can:TRANSPORT (can:socketcan:can0, can:slcan-tcp:HOST:PORT,
# can:slcan-pty:PATH) flashes over CAN: feederctl flash with the update file
# (the image for the node's update target slot, then the reset into it; the
# node FLASH_NODE, default 1). Without VIA: the board's own flasher.
FLASH_NODE ?= 1
ifneq ($(filter can:%,$(VIA)),)
flash: $(BOARD_IMAGES_$(BOARD)) $(FEEDERCTL)
	$(board_check)
	$(FEEDERCTL) --can $(patsubst can:%,%,$(VIA)) --node $(FLASH_NODE) flash $(BUILD)/$(BOARD)/feeder.update
else
flash: $(BOARD_IMAGES_$(BOARD))
	$(board_check)
	$(if $(VIA),@echo "make flash: VIA=$(VIA): expected can:TRANSPORT (can:socketcan:can0, can:slcan-tcp:HOST:PORT, can:slcan-pty:PATH)" >&2; exit 2)
	$(BOARD_FLASH_$(BOARD))
endif

firmware-budget: $(BOARD_ELF_$(BOARD)) boards/check-budget.sh
	$(board_check)
	ARM_PREFIX=$(ARM_PREFIX) sh boards/check-budget.sh $(BOARD_ELF_$(BOARD)) $(BOARD_BUDGET_$(BOARD))

board-objs: $(BOARD_OBJS_$(BOARD))
	$(board_check)
