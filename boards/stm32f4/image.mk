# boards/stm32f4/image.mk - the images of an STM32F4 board (included by
# family.mk; its board template calls boot_images):
#
#   $(MKIMAGE)          the host tool that seals an image's header, writes
#                       its bytes (and the factory copy) and the update file
#                       (host-sim/mkimage/mkimage.mk, included before)
#   $(call boot_images,P,BOARD_ID,SLOT_A,SIZE_A,SLOT_B,SIZE_B)
#                       the rules of a board whose variables have prefix P
#                       (P_OUT, P_LDFLAGS, P_LDLIBS, P_BOARD_OBJ, P_FW_OBJ,
#                       P_LDSCRIPTS, P_BOOT_OBJ, P_BOOT_LDFLAGS,
#                       P_BOOT_LDSCRIPTS): into $(P_OUT)/
#       feeder.elf (.map)   the application linked for slot A, sealed
#       feeder-b.elf (.map) the same for slot B
#       feeder.bin, feeder-b.bin   each image's bytes from its slot's start
#                           (state words erased: an update's content)
#       feeder.hex          slot A's, for a debugger
#       feeder-factory.bin  slot A's committed and confirmed (the first flash;
#                           QEMU's read-only slot A)
#       feeder.update       the update file with both (update_file.h)
#       boot.elf, .bin, .hex, .map   the bootloader (sector 0)
#       flash-all.hex       the bootloader and the factory slot A: the first
#                           flash (make flash)
#
# make firmware BOARD=B [VERSION=x.y.z] [SECURITY_COUNTER=N] [SIGNING_KEY=FILE.pem]
#               [BOOT_PUBKEY=FILE.pem] [FW_EXTRA_CFLAGS=... [FW_EXTRA_SRC=...]] [FW_OUT=dir]:
# VERSION (firmware/firmware.mk, 15 characters at most) goes into the
# firmware's DeviceInfo and the header; SECURITY_COUNTER into the header;
# every image is signed with SIGNING_KEY (default: the development key) and
# the bootloader built in the same call embeds its public half, or
# BOOT_PUBKEY (host-sim/mkimage/mkimage.mk), so one build's boot.elf and
# feeder.update belong together. FW_EXTRA_CFLAGS is added to the
# application's compiler flags (e.g. -DFW_TEST_STALL_BEFORE_WATCHDOG), of
# every source or, with FW_EXTRA_SRC, of those only (the rest then the
# board's own objects: name every source that reads the flags); FW_OUT
# puts the board's outputs and objects in another directory. A change of any
# of these rebuilds what it goes into (a stamp per output directory).

# (stm32f4_stamp: family.mk; flags_stamp and boot_key_header: host-sim/mkimage/mkimage.mk)

# $(call boot_images,P,BOARD_ID,SLOT_A,SIZE_A,SLOT_B,SIZE_B)
define boot_images
$(1)_SEAL = --board-id $(2) --version '$$(VERSION)' --counter $$(SECURITY_COUNTER) --key $$(SIGN_KEY)
$$(call stm32f4_stamp,$(1),$$($(1)_OUT)/seal.stamp,$$(VERSION) $$(SECURITY_COUNTER) $$(SIGN_KEY))

$$($(1)_OUT)/feeder.elf: $$($(1)_BOARD_OBJ) $$($(1)_FW_OBJ) $$($(1)_LDSCRIPTS) $$(MKIMAGE) $$($(1)_OUT)/seal.stamp $$(SIGN_KEY)
	$$(if $$(FIRMWARE_SRC),,$$(error $$@ needs the firmware: FIRMWARE_SRC is empty (firmware/firmware.mk)))
	$$(ARM_CC) $$($(1)_LDFLAGS) -Wl,--defsym=IMAGE_SLOT=0 -Wl,-Map=$$($(1)_OUT)/feeder.map \
	    $$($(1)_BOARD_OBJ) $$($(1)_FW_OBJ) $$($(1)_LDLIBS) -o $$@.tmp
	$$(MKIMAGE) seal $$@.tmp $$($(1)_SEAL) --slot 0 --addr $(3) --size $(4)
	mv $$@.tmp $$@
	$$(ARM_SIZE) $$@

$$($(1)_OUT)/feeder-b.elf: $$($(1)_BOARD_OBJ) $$($(1)_FW_OBJ) $$($(1)_LDSCRIPTS) $$(MKIMAGE) $$($(1)_OUT)/seal.stamp $$(SIGN_KEY)
	$$(ARM_CC) $$($(1)_LDFLAGS) -Wl,--defsym=IMAGE_SLOT=1 -Wl,-Map=$$($(1)_OUT)/feeder-b.map \
	    $$($(1)_BOARD_OBJ) $$($(1)_FW_OBJ) $$($(1)_LDLIBS) -o $$@.tmp
	$$(MKIMAGE) seal $$@.tmp $$($(1)_SEAL) --slot 1 --addr $(5) --size $(6)
	mv $$@.tmp $$@

$$($(1)_OUT)/feeder.bin: $$($(1)_OUT)/feeder.elf
	$$(MKIMAGE) bin $$< --board-id $(2) --slot 0 --addr $(3) --size $(4) -o $$@
$$($(1)_OUT)/feeder-b.bin: $$($(1)_OUT)/feeder-b.elf
	$$(MKIMAGE) bin $$< --board-id $(2) --slot 1 --addr $(5) --size $(6) -o $$@
$$($(1)_OUT)/feeder-factory.bin: $$($(1)_OUT)/feeder.elf
	$$(MKIMAGE) bin $$< --board-id $(2) --slot 0 --addr $(3) --size $(4) --factory -o $$@
$$($(1)_OUT)/feeder.hex: $$($(1)_OUT)/feeder.elf
	$$(ARM_OBJCOPY) -O ihex $$< $$@
$$($(1)_OUT)/feeder.update: $$($(1)_OUT)/feeder.elf $$($(1)_OUT)/feeder-b.elf
	$$(MKIMAGE) update --board-id $(2) -o $$@ $$($(1)_OUT)/feeder.elf $(3) $(4) $$($(1)_OUT)/feeder-b.elf $(5) $(6)

$$($(1)_OUT)/boot.elf: $$($(1)_BOOT_OBJ) $$($(1)_BOOT_LDSCRIPTS)
	$$(ARM_CC) $$($(1)_BOOT_LDFLAGS) -Wl,-Map=$$($(1)_OUT)/boot.map $$($(1)_BOOT_OBJ) -lgcc -o $$@
	$$(ARM_SIZE) $$@
$$($(1)_OUT)/boot.bin: $$($(1)_OUT)/boot.elf
	$$(ARM_OBJCOPY) -O binary --gap-fill 0xff $$< $$@
$$($(1)_OUT)/boot.hex: $$($(1)_OUT)/boot.elf
	$$(ARM_OBJCOPY) -O ihex $$< $$@
# Intel HEX: each part sets its own extended addresses; the first one's
# end-of-file record goes.
$$($(1)_OUT)/flash-all.hex: $$($(1)_OUT)/boot.hex $$($(1)_OUT)/feeder-factory.bin
	$$(ARM_OBJCOPY) -I binary -O ihex --change-addresses $(3) $$($(1)_OUT)/feeder-factory.bin $$@.slot
	grep -v '^:00000001FF' $$($(1)_OUT)/boot.hex > $$@.tmp
	cat $$@.slot >> $$@.tmp
	rm -f $$@.slot
	mv $$@.tmp $$@

$(1)_BOOT_FILES := $$($(1)_OUT)/boot.elf $$($(1)_OUT)/boot.bin $$($(1)_OUT)/boot.hex
$(1)_IMAGES := $$($(1)_OUT)/feeder.elf $$($(1)_OUT)/feeder-b.elf $$($(1)_OUT)/feeder.bin \
               $$($(1)_OUT)/feeder-b.bin $$($(1)_OUT)/feeder.hex $$($(1)_OUT)/feeder-factory.bin \
               $$($(1)_OUT)/feeder.update $$($(1)_OUT)/boot.elf $$($(1)_OUT)/boot.bin \
               $$($(1)_OUT)/boot.hex $$($(1)_OUT)/flash-all.hex
endef
