# boards/qemu-netduinoplus2/board.mk - the firmware on QEMU's netduinoplus2 machine (an
# STM32F405): TIM2 tick, SLCAN on USART1, outputs and sensor as memory (README.md; the
# build: boards/stm32f4/family.mk).
#
#   make firmware BOARD=qemu-netduinoplus2 [VERSION=...] [FW_EXTRA_CFLAGS=...] [FW_OUT=dir]
#       build/qemu-netduinoplus2/: slot A's application (feeder.elf), slot B's (feeder-b.elf;
#       both slots SRAM), feeder.update, the bootloader boot.elf, feeder-factory.bin
#   make qemu [QEMU_PORT=7010 | PORT=7010]    (qemu.mk)
#   make test    tests/qemu/ (tests/qemu/qemu-tests.mk)

QNP2 := qemu-netduinoplus2
# Not clock.c (no RCC under QEMU), flash.c / nvm.c (no flash interface), iwdg.c / watchdog.c
# (no IWDG), timebase.c (TIM2 is the tick here), gpio.c (no GPIO model; nothing to route).
QNP2_FAMILY_SRC := startup.c fault.c reset_cause.c core.c libc_mem.c udivmod64.c image_header.c edge_in.c
QNP2_SRC := hal_board.c tick/hal_tick.c hal_time.c tick/hal_adc.c hal_nvm.c hal_cset_nvm.c tick/hal_watchdog.c \
            hal_can.c slcan_dev.c hal_image.c ram_flash.c counter_ram.c iwdg_block.c hal_io.c
QNP2_LD := qemu.ld slots.ld keep.ld
QNP2_BOOT_FAMILY_SRC := startup.c fault.c reset_cause.c libc_mem.c
QNP2_BOOT_SRC := hal_can.c slcan_dev.c hal_time.c ram_flash.c hal_nvm.c hal_cset_nvm.c counter_ram.c iwdg_block.c
# the bootloader listens at the stored node id and bit rate (boot_config reads the configuration store)
QNP2_BOOT_FW_SRC := firmware/boot/core/boot_config.c firmware/store/config_store.c
QNP2_BOOT_LD := boot/boot.ld slots.ld keep.ld
# board id 2 (hal_image.h HAL_IMAGE_BOARD_QEMU_NETDUINOPLUS2), slots A and B (slots.ld: both SRAM)
QNP2_IMAGE := 2 0x20020000 65536 0x20004000 65536
# the reference board's budgets: the same MCU, the same firmware
QNP2_BUDGET := 65536 16384
QNP2_BOOT_BUDGET := 16384 16193
QNP2_FLASH = @echo "qemu-netduinoplus2 is not a board to flash: it runs under QEMU (make qemu)"; exit 2
$(eval $(call stm32f4_board,QNP2))

include $(QNP2_DIR)/qemu.mk
include tests/qemu/qemu-tests.mk
