# boards/stm32f405-feeder/board.mk - the reference controller board (README.md;
# the build: boards/stm32f4/family.mk).
#
#   make firmware BOARD=stm32f405-feeder [VERSION=x.y.z] [FW_EXTRA_CFLAGS=...] [FW_OUT=dir]
#       into build/stm32f405-feeder/ (or FW_OUT): slot A's application (feeder.elf/.bin/.hex),
#       slot B's (feeder-b.elf/.bin), feeder.update, the bootloader boot.elf/.bin/.hex and
#       flash-all.hex (bootloader + the factory slot A); sizes printed
#   make flash BOARD=stm32f405-feeder [VIA=can:...]
#       OpenOCD through an ST-Link: flash-all.hex (sectors 0 and 5 only; the configuration and
#       coefficient sectors stay), verify, reset; VIA=can:TRANSPORT: feederctl flash instead
# Flash: sector 0 bootloader (its key block in the last 64 bytes), 1-2 configuration, 3-4
# coefficient sets, 5 slot A, 6 slot B, 7 the minimum security counter's record.

F405 := stm32f405-feeder
F405_FAMILY_SRC := startup.c fault.c reset_cause.c core.c clock.c poll.c flash.c nvm.c cset_nvm.c iwdg.c \
                   watchdog.c timebase.c gpio.c libc_mem.c udivmod64.c image_header.c counter_flash.c edge_in.c
F405_SRC := hal_board.c pins.c io.c tick/hal_tick.c tick/hal_adc.c hal_can.c tick/bridge_pwm.c adc_inj.c bxcan.c \
            bxcan_timing.c bxcan_filter.c hal_image.c
F405_LD := feeder.ld slots.ld
# the bootloader: bxCAN at the configured bit rate (boot_config reads the configuration store)
F405_BOOT_FW_SRC := firmware/boot/core/boot_config.c firmware/store/config_store.c
F405_BOOT_FAMILY_SRC := startup.c fault.c reset_cause.c clock.c poll.c flash.c nvm.c iwdg.c watchdog.c \
                        timebase.c gpio.c libc_mem.c counter_flash.c
F405_BOOT_SRC := pins.c hal_can.c bxcan.c bxcan_timing.c bxcan_filter.c
F405_BOOT_LD := boot/boot.ld slots.ld
# board id 1 (hal_image.h HAL_IMAGE_BOARD_STM32F405_FEEDER), slots A and B (slots.ld)
F405_IMAGE := 1 0x08020000 131072 0x08040000 131072
# the application: 64 KiB of flash (the team's budget), its 512-byte header block included, and 16 KiB of RAM;
# the bootloader: its sector, and its RAM region (16 KiB less the shared block)
F405_BUDGET := 65536 16384
F405_BOOT_BUDGET := 16384 16321
# OpenOCD's stock scripts (Debian: /usr/share/openocd/scripts/); OpenOCD erases only the
# sectors the file touches
F405_FLASH = openocd -f interface/stlink.cfg -f target/stm32f4x.cfg -c "program $(F405_OUT)/flash-all.hex verify reset exit"
$(eval $(call stm32f4_board,F405))
# the file F405_FLASH programs: make firmware names it last
BOARD_FLASH_FILE_$(F405) = $(F405_OUT)/flash-all.hex
