# boards/stm32f4/family.mk - what every STM32F4 board's build shares
# (included by boards/boards.mk before the boards' board.mk): the compiler
# and linker flags, the optimisation by folder (boards.mk's fw_opt), the
# objects built outside link-time optimisation, the bootloader's portable
# part, and the images (image.mk). A board.mk names its parts and calls the
# template, as tinyusb's boards do with their family.mk:
#
#   P := <board>            its name; its folder is boards/<board>/
#   P_FAMILY_SRC            the family's sources it links (in boards/stm32f4/)
#   P_SRC                   its own sources (in its folder; the tick's in tick/)
#   P_LD                    its application linker scripts, the one given to
#                           the linker first (the family's memory map and
#                           sections.ld are added)
#   P_BOOT_FAMILY_SRC, P_BOOT_SRC, P_BOOT_LD   the same for its bootloader
#                           (boot/boot_main.c is added)
#   P_BOOT_FW_SRC           portable sources its bootloader adds (optional)
#   P_IMAGE                 "BOARD_ID SLOT_A SIZE_A SLOT_B SIZE_B" (hal_image.h's
#                           board id; the slots as in its slots.ld)
#   P_BUDGET, P_BOOT_BUDGET "FLASH_MAX RAM_MAX" in bytes
#   P_FLASH                 the command that programs it (make flash)
#   $(eval $(call stm32f4_board,P))
#
# The template defines P_DIR, P_OUT (FW_OUT when BOARD is this board),
# P_ELF, P_BOOT_ELF, P_GEN, P_BOARD_SRC, P_BOARD_OBJ, P_FW_OBJ, P_CFLAGS,
# P_CPPFLAGS, P_LDFLAGS, P_BOOT_OBJ, ... (the analysis builds from them:
# tests/analysis/analysis.mk) and the BOARD_*_<board> variables of boards.mk.

STM32F4_DIR := boards/stm32f4
# The STM32F405 boards' memory map and the common output sections.
STM32F4_LDSCRIPTS := $(STM32F4_DIR)/stm32f405xg-memory.ld $(STM32F4_DIR)/sections.ld
# The application's flags, without the optimisation (fw_opt, per source).
# FW_ASSERT_FILE=0: a failed FW_ASSERT records its call site's address, not
# a file name (firmware/base/assert.h: the strings would cost flash);
# FW_CFG_NAMES=0: the parameters' names stay with the tools (store/config.h).
# VERSION goes only into the sources that print it (FW_VERSION_SRC), so an
# image of another version (FW_OUT=dir VERSION=...) links the board's own
# objects but theirs.
# FW_EXTRA_CFLAGS (image.mk) goes into every source, or with FW_EXTRA_SRC=
# only into those (a test variant whose -D one file reads: the rest is
# the board's own objects, as for VERSION).
STM32F4_CFLAGS := $(ARM_CORTEX_M4) -std=c11 -ffreestanding $(WARN) -DFW_ASSERT_FILE=0 -DFW_CFG_NAMES=0 -g \
                  -ffunction-sections -fdata-sections -fstack-usage -MMD -MP $(if $(FW_EXTRA_SRC),,$(FW_EXTRA_CFLAGS))
# memcpy & co and the start-up: GCC would turn their byte loops back into
# calls (memcpy's own, and the reset handler's before .data exists); they
# stay out of link-time optimisation too.
# udivmod64.c (__udivmoddi4) likewise: libgcc calls it after LTO has run.
STM32F4_NOLTO_SRC := $(STM32F4_DIR)/libc_mem.c $(STM32F4_DIR)/startup.c $(STM32F4_DIR)/udivmod64.c
stm32f4_nolto = $(if $(filter $(STM32F4_NOLTO_SRC),$(1)),-fno-tree-loop-distribute-patterns -fno-lto)
# No C library and no start files: start-up, memcpy & co are ours; libgcc
# only for integer helpers (no heap: nothing defines _sbrk).
STM32F4_LDFLAGS := $(ARM_CORTEX_M4) -nostartfiles -nostdlib -Wl,--gc-sections -Wl,--fatal-warnings \
                   -Wl,--print-memory-usage

# The bootloader's portable sources (every board's): the core, the image
# format, its signature check and the update writer, the security counter's
# record, the Cortex-M4 start of an image and its key block, the block
# transfer, the CRC-32, SHA-512 and Ed25519.
STM32F4_BOOT_SRC := firmware/boot/core/boot_core.c firmware/boot/common/image.c firmware/boot/common/update_writer.c \
                    firmware/boot/common/image_sig.c firmware/boot/common/sec_counter.c $(STM32F4_DIR)/boot_cm4.c \
                    $(STM32F4_DIR)/boot_key_block.c $(FW_PROTO_CODEC_SRC) firmware/proto/transfer.c \
                    firmware/base/crc32.c firmware/base/sha512.c firmware/base/ed25519.c
# -Os: the bootloader's budget is its sector (16 KiB); nothing in it is timed.
# FW_ASSERT_TRAP: its assertions are UDF traps (base/assert.h), 2 bytes a site.
# VERSION goes into boot_main.c only (the one that reads it: the template).
BOOT_OPT := -Os -flto
BOOT_CFLAGS := $(ARM_CORTEX_M4) -std=c11 -ffreestanding $(WARN) -DFW_ASSERT_FILE=0 -DFW_ASSERT_TRAP $(BOOT_OPT) -g \
               -ffunction-sections -fdata-sections -fstack-usage -MMD -MP

include $(STM32F4_DIR)/image.mk

# Every board of the family (prefixes): the analysis builds each.
STM32F4_BOARDS :=

# $(call stm32f4_stamp,P,FILE,TEXT): board P's flags_stamp (mkimage.mk),
# but in a variant's make (FW_OUT=dir BOARD=B with its VERSION,
# SECURITY_COUNTER or FW_EXTRA_CFLAGS), which builds B's outputs only, the
# other boards' stamps are left as their own builds wrote them. Rewritten
# there, with the variant's VERSION or flags, they made the next plain make
# rebuild those boards (make test's variants left build/stm32f405-feeder/
# and build/qemu-netduinoplus2/ stamped 1.0.1: test-budgets.sh's make then
# relinked both boards, and twin-v101's make compiled the F405 objects
# again after qemu-wdg's had stamped them with its -D). (The key's stamp,
# boot_key_header, is the build's key in every make.)
stm32f4_stamp = $(if $(and $(FW_OUT),$(filter-out $(BOARD),$($(1)))),,$(eval $(call flags_stamp,$(2),$(3))))

# $(call stm32f4_board,P)
define stm32f4_board
STM32F4_BOARDS += $(1)
$(1)_DIR := boards/$$($(1))
$(1)_OUT := $$(if $$(and $$(FW_OUT),$$(filter $$($(1)),$$(BOARD))),$$(FW_OUT),$$(BUILD)/$$($(1)))
$(1)_ELF := $$($(1)_OUT)/feeder.elf
$(1)_BOOT_ELF := $$($(1)_OUT)/boot.elf
$(1)_GEN := $$(BUILD)/$$($(1))/gen/feeder_coeffs.h

# the application: the family's and the board's sources (the board's image
# HAL reads the image format), the portable firmware
$(1)_BOARD_SRC := $$(addprefix $$(STM32F4_DIR)/,$$($(1)_FAMILY_SRC)) $$(addprefix $$($(1)_DIR)/,$$($(1)_SRC)) \
                  firmware/boot/common/image.c
# The objects: the board's (in $(BUILD)/<board>/obj/) for an image that
# differs from the board's own by its version and counter only (FW_OUT
# without FW_EXTRA_CFLAGS), but for the sources the version goes into,
# which are built for it in P_OUT (P_OWN_SRC: with FW_EXTRA_SRC, those
# too); in P_OUT all of them when FW_EXTRA_CFLAGS changes every source's
# flags.
$(1)_OWN_SRC := $$(FW_VERSION_SRC) $$(if $$(FW_EXTRA_CFLAGS),$$(FW_EXTRA_SRC))
$(1)_OBJ_OUT := $$(if $$(and $$(FW_EXTRA_CFLAGS),$$(if $$(FW_EXTRA_SRC),,1)),$$($(1)_OUT),$$(BUILD)/$$($(1)))
# (in the sources' order: the link's order moves the image's layout)
$(1)_obj_of = $$(foreach f,$$(1),$$(if $$(filter $$(f),$$($(1)_OWN_SRC)),$$($(1)_OUT),$$($(1)_OBJ_OUT))/obj/$$(f:%.c=%.o))
$(1)_BOARD_OBJ := $$(call $(1)_obj_of,$$($(1)_BOARD_SRC))
$(1)_FW_OBJ := $$(call $(1)_obj_of,$$(FIRMWARE_SRC))
$(1)_CFLAGS := $$(STM32F4_CFLAGS)
$(1)_CPPFLAGS := -I. -I$$(BUILD)/$$($(1))/gen
$(1)_LDSCRIPTS := $$(addprefix $$($(1)_DIR)/,$$($(1)_LD)) $$(STM32F4_LDSCRIPTS)
$(1)_LDFLAGS := $$(STM32F4_LDFLAGS) $$(FW_OPT) -L$$(STM32F4_DIR) -L$$($(1)_DIR) -T$$(firstword $$($(1)_LDSCRIPTS))
$(1)_LDLIBS := -lgcc

$$($(1)_OBJ_OUT)/obj/%.o: %.c $$($(1)_OBJ_OUT)/flags.stamp
	@mkdir -p $$(@D)
	$$(ARM_CC) $$($(1)_CFLAGS) $$(call fw_opt,$$<) $$(call stm32f4_nolto,$$<) $$($(1)_CPPFLAGS) -c $$< -o $$@
# the version's sources and FW_EXTRA_SRC (a rule of their own, as P_OUT
# may be P_OBJ_OUT)
$$($(1)_OWN_SRC:%.c=$$($(1)_OUT)/obj/%.o): $$($(1)_OUT)/obj/%.o: %.c $$($(1)_OBJ_OUT)/flags.stamp $$($(1)_OUT)/version.stamp
	@mkdir -p $$(@D)
	$$(ARM_CC) $$($(1)_CFLAGS) $$(if $$(filter $$<,$$(FW_VERSION_SRC)),$$(FW_VERSION_DEF)) \
	    $$(if $$(filter $$<,$$(FW_EXTRA_SRC)),$$(FW_EXTRA_CFLAGS)) $$(call fw_opt,$$<) $$(call stm32f4_nolto,$$<) \
	    $$($(1)_CPPFLAGS) -c $$< -o $$@
$$(call stm32f4_stamp,$(1),$$($(1)_OUT)/version.stamp,$$(strip $$(FW_VERSION_DEF) $$(if $$(FW_EXTRA_SRC),$$(FW_EXTRA_CFLAGS) $$(FW_EXTRA_SRC))))
# the firmware includes the generated coefficients header
$$($(1)_FW_OBJ) $$($(1)_BOARD_OBJ): | $$($(1)_GEN)

# the bootloader (sector 0): the portable part, the board's own
$(1)_BOOT_SRC := $$($(1)_DIR)/boot/boot_main.c $$(STM32F4_BOOT_SRC) $$($(1)_BOOT_FW_SRC) \
                 $$(addprefix $$(STM32F4_DIR)/,$$($(1)_BOOT_FAMILY_SRC)) \
                 $$(addprefix $$($(1)_DIR)/,$$($(1)_BOOT_SRC))
# Its objects: the board's (in $(BUILD)/<board>/boot-obj/), but for the
# sources the version or the key goes into (P_BOOT_OWN_SRC: boot_main.c
# prints VERSION, the key block embeds the build's key), built in P_OUT: a
# variant's bootloader (FW_OUT=dir VERSION=...) compiles two files, not all.
$(1)_BOOT_OWN_SRC := $$($(1)_DIR)/boot/boot_main.c $$(STM32F4_DIR)/boot_key_block.c
$(1)_BOOT_OBJ := $$(foreach f,$$($(1)_BOOT_SRC),$$(if $$(filter $$(f),$$($(1)_BOOT_OWN_SRC)),$$($(1)_OUT),$$(BUILD)/$$($(1)))/boot-obj/$$(f:%.c=%.o))
# the key block's initialisers, generated for the build's key (mkimage.mk)
$(1)_BOOT_CPPFLAGS := -I. -I$$($(1)_OUT)/key
$$(eval $$(call boot_key_header,$$($(1)_OUT)))
$$($(1)_OUT)/boot-obj/$$(STM32F4_DIR)/boot_key_block.o: $$($(1)_OUT)/key/boot_key_gen.h
$(1)_BOOT_LDSCRIPTS := $$(addprefix $$($(1)_DIR)/,$$($(1)_BOOT_LD)) $$(STM32F4_LDSCRIPTS)
$(1)_BOOT_LDFLAGS := $$(STM32F4_LDFLAGS) $$(BOOT_OPT) -L$$(STM32F4_DIR) -L$$($(1)_DIR) -T$$(firstword $$($(1)_BOOT_LDSCRIPTS))
$$(BUILD)/$$($(1))/boot-obj/%.o: %.c $$(BUILD)/$$($(1))/boot-flags.stamp
	@mkdir -p $$(@D)
	$$(ARM_CC) $$(BOOT_CFLAGS) $$(call stm32f4_nolto,$$<) -I. -c $$< -o $$@
# (a rule of their own, as P_OUT may be $(BUILD)/<board>)
$$($(1)_BOOT_OWN_SRC:%.c=$$($(1)_OUT)/boot-obj/%.o): $$($(1)_OUT)/boot-obj/%.o: %.c $$(BUILD)/$$($(1))/boot-flags.stamp \
        $$($(1)_OUT)/boot-version.stamp
	@mkdir -p $$(@D)
	$$(ARM_CC) $$(BOOT_CFLAGS) $$(FW_VERSION_DEF) $$(call stm32f4_nolto,$$<) $$($(1)_BOOT_CPPFLAGS) -c $$< -o $$@

$$(call stm32f4_stamp,$(1),$$($(1)_OBJ_OUT)/flags.stamp,$$($(1)_CFLAGS) $$(FW_OPT) $$(FW_SIZE_OPT) $$(FW_TICK_PATHS) \
        $$($(1)_CPPFLAGS))
$$(call stm32f4_stamp,$(1),$$(BUILD)/$$($(1))/boot-flags.stamp,$$(BOOT_CFLAGS))
$$(call stm32f4_stamp,$(1),$$($(1)_OUT)/boot-version.stamp,$$(FW_VERSION_DEF))
$$(eval $$(call boot_images,$(1),$$(word 1,$$($(1)_IMAGE)),$$(word 2,$$($(1)_IMAGE)),$$(word 3,$$($(1)_IMAGE)),$$(word 4,$$($(1)_IMAGE)),$$(word 5,$$($(1)_IMAGE))))

BOARDS += $$($(1))
BOARD_IMAGES_$$($(1)) := $$(if $$(BOOT_ONLY),$$($(1)_BOOT_FILES),$$($(1)_IMAGES))
BOARD_SIGNS_$$($(1)) := 1
BOARD_ELF_$$($(1)) := $$($(1)_ELF)
BOARD_BOOT_ELF_$$($(1)) := $$($(1)_BOOT_ELF)
BOARD_OBJS_$$($(1)) := $$($(1)_BOARD_OBJ)
BOARD_BUDGET_$$($(1)) := $$($(1)_BUDGET)
BOARD_BOOT_BUDGET_$$($(1)) := $$($(1)_BOOT_BUDGET)
BOARD_FLASH_$$($(1)) = $$($(1)_FLASH)
endef
