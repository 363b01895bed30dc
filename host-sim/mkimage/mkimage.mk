# host-sim/mkimage/: the host tool that seals an application image's header,
# writes its bytes (and the factory copy) and the update file
# (firmware/boot/common/update_file.h); the board images' rules
# (boards/stm32f4/image.mk) run it. Built from the sources the bootloader
# uses for the format: firmware/boot/common/image.c, firmware/base/crc32.c
# (and the host's fw_assert_failed, for image.c's preconditions).

MKIMAGE := $(HOST)/mkimage
MKIMAGE_SRC := host-sim/mkimage/mkimage.c firmware/boot/common/image.c firmware/base/crc32.c host-sim/hal/fw_assert_host.c
$(MKIMAGE): $(MKIMAGE_SRC) firmware/base/assert.h firmware/boot/common/image.h firmware/boot/common/update_file.h hal/hal_image.h firmware/base/crc32.h
	@mkdir -p $(@D)
	$(HOST_CC) $(filter-out -MMD -MP,$(HOST_CFLAGS)) $(MKIMAGE_SRC) -o $@
HOST_TOOLS += $(MKIMAGE)
