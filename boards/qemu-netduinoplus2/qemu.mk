# boards/qemu-netduinoplus2/qemu.mk - make qemu: the emulated board, as a flashed board
# starts (included by board.mk).

# -icount shift=3,sleep=off: one instruction = 8 ns of virtual time and no
# waiting for the host clock, so the 40 kHz tick runs at full rate (about
# 1.7x faster than wall time here) instead of crawling (~300 ticks per wall
# second without it). Periods in the firmware are ticks: virtual time.
# nodelay: the serial line's TCP socket without Nagle's algorithm. QEMU
# writes what the USART sends a byte at a time; with Nagle, the rest of a
# reply waited for the host's delayed ACK (40 ms), so every command's
# answer took ~45 ms (a feederctl info 0.6 s, a 45 KiB flash's windows
# seconds); without it ~2 ms.
QEMU_SYSTEM_ARM ?= qemu-system-arm
QEMU_PORT ?= 7010
# `make qemu PORT=N` too (from the command line only: PORT in the
# environment is too common a name to trust)
ifeq ($(origin PORT),command line)
QEMU_PORT := $(PORT)
endif
# The bootloader as the kernel (flash sector 0, its vectors at 0), the
# factory image (committed, confirmed) in the ROM staging area at
# 0x08020000, which the bootloader's cold start copies into slot A (SRAM,
# slots.ld): as a flashed board starts.
QEMU_IMAGES := $(QNP2_BOOT_ELF) $(QNP2_OUT)/feeder-factory.bin
QEMU_ARGS = -M netduinoplus2 -nographic -kernel $(QNP2_BOOT_ELF) \
            -device loader,file=$(QNP2_OUT)/feeder-factory.bin,addr=0x08020000,force-raw=on -icount shift=3,sleep=off \
            -serial tcp:127.0.0.1:$(QEMU_PORT),server,nowait,nodelay -monitor stdio

.PHONY: qemu
qemu: $(QEMU_IMAGES)
	@echo "qemu: USART1 (the SLCAN adapter) on 127.0.0.1:$(QEMU_PORT)"
	@echo "  python-can: can.Bus(interface='slcan', channel='socket://127.0.0.1:$(QEMU_PORT)', bitrate=500000, sleep_after_open=0)"
	@echo "  the QEMU monitor is on this terminal: 'quit' ends it, 'system_reset' resets the MCU"
	$(QEMU_SYSTEM_ARM) $(QEMU_ARGS)

