# host-sim/mkimage/: the host tool that seals and signs an application
# image's header, writes its bytes (and the factory copy), the update file
# (firmware/boot/common/update_file.h) and the bootloader's key block; the
# board images' rules (boards/stm32f4/image.mk) run it. Built from the
# sources the bootloader uses for the format and the check
# (firmware/boot/common/image.c, image_sig.c; firmware/base/; the host's
# fw_assert_failed, for their preconditions), signing with OpenSSL's
# libcrypto (Debian: libssl-dev).
#
# The keys (make firmware ... SIGNING_KEY=FILE.pem BOOT_PUBKEY=FILE.pem):
#   SIGNING_KEY   the Ed25519 private key (openssl genpkey -algorithm ed25519)
#                 the images are signed with; default: the development key
#                 $(DEV_SIGNING_KEY), made once by the first build that needs
#                 it (umask 077) and named on every build. Never committed
#                 (.gitignore: build/, *.pem), never printed.
#   BOOT_PUBKEY   the public key (openssl pkey -pubout) the bootloader and
#                 host-sim are built for; default: SIGNING_KEY's public half.
#                 Without SIGNING_KEY, make firmware builds the bootloader
#                 only (the factory flow: the private key stays elsewhere).
#   SECURITY_COUNTER  the images' security counter (hal/hal_image.h), default 0.

MKIMAGE := $(HOST)/mkimage
MKIMAGE_SRC := host-sim/mkimage/mkimage.c firmware/boot/common/image.c firmware/boot/common/image_sig.c \
               firmware/base/crc32.c firmware/base/sha512.c firmware/base/ed25519.c host-sim/hal/fw_assert_host.c
# Linked from the host objects host-sim's libraries are made of (the
# Makefile's host rule: the firmware's modules freestanding, as in
# libfwbase.a and libfwboot.a), not compiled again from the sources.
$(MKIMAGE): $(MKIMAGE_SRC:%.c=$(HOST)/obj/%.o)
	@mkdir -p $(@D)
	$(HOST_CC) $^ -lcrypto -o $@
HOST_TOOLS += $(MKIMAGE)

DEV_SIGNING_KEY := $(BUILD)/keys/dev-ed25519.pem
SIGNING_KEY ?=
BOOT_PUBKEY ?=
SECURITY_COUNTER ?= 0
# the private key the images are signed with
SIGN_KEY := $(if $(SIGNING_KEY),$(SIGNING_KEY),$(DEV_SIGNING_KEY))
# what the bootloader's key block (and host-sim's key) is made from
BOOT_KEY_ARG := $(if $(BOOT_PUBKEY),--pub $(BOOT_PUBKEY),--key $(SIGN_KEY))
BOOT_KEY_SRC := $(if $(BOOT_PUBKEY),$(BOOT_PUBKEY),$(SIGN_KEY))
# make firmware with BOOT_PUBKEY and no SIGNING_KEY: the bootloader only
BOOT_ONLY := $(if $(BOOT_PUBKEY),$(if $(SIGNING_KEY),,1))

$(DEV_SIGNING_KEY):
	@mkdir -p $(@D)
	@umask 077 && openssl genpkey -algorithm ed25519 -out $@.tmp && mv $@.tmp $@
	@echo "signing: made the development key $@ (once; private: never commit it nor give it away)"

# Said on every build that signs or embeds a key (boards.mk's firmware,
# flash and qemu goals depend on it).
.PHONY: signing-note
signing-note: $(MKIMAGE) $(BOOT_KEY_SRC)
	@if [ -n "$(BOOT_ONLY)" ]; then \
	    echo "signing: BOOT_PUBKEY=$(BOOT_PUBKEY) (key id $$($(MKIMAGE) key-id --pub $(BOOT_PUBKEY))): the bootloader only, no image signed (no SIGNING_KEY)"; \
	elif [ -z "$(SIGNING_KEY)" ]; then \
	    echo "signing: with the DEVELOPMENT key $(DEV_SIGNING_KEY) (key id $$($(MKIMAGE) key-id --key $(SIGN_KEY))), made by this tree's first build: not for a product (SIGNING_KEY=FILE.pem)"; \
	else \
	    echo "signing: with SIGNING_KEY=$(SIGNING_KEY) (key id $$($(MKIMAGE) key-id --key $(SIGN_KEY))), security counter $(SECURITY_COUNTER)"; \
	fi
	@if [ -n "$(BOOT_PUBKEY)" ] && [ -n "$(SIGNING_KEY)" ] && \
	    [ "$$($(MKIMAGE) key-id --pub $(BOOT_PUBKEY))" != "$$($(MKIMAGE) key-id --key $(SIGNING_KEY))" ]; then \
	    echo "signing: BOOT_PUBKEY is not SIGNING_KEY's public half: the bootloader would refuse every image" >&2; exit 2; \
	fi

# $(call flags_stamp,FILE,TEXT): FILE holds TEXT, rewritten (so newer)
# only when TEXT changed; what depends on it is rebuilt then. Used with
# $(eval) (here, and by boards/stm32f4/family.mk and image.mk).
define flags_stamp
ifneq ($$(file <$(1)),$(2))
$$(shell mkdir -p $(dir $(1)))
$$(file >$(1),$(2))
endif
endef

# $(call boot_key_header,OUT_DIR): $(OUT_DIR)/key/boot_key_gen.h, the key
# block's initialisers for BOOT_KEY_SRC (regenerated when the key file or
# the choice of key changes: a stamp per output directory).
define boot_key_header
$$(eval $$(call flags_stamp,$(1)/key/key.stamp,$$(BOOT_KEY_ARG)))
$(1)/key/boot_key_gen.h: $$(MKIMAGE) $$(BOOT_KEY_SRC) $(1)/key/key.stamp
	@mkdir -p $$(@D)
	$$(MKIMAGE) key-header $$(BOOT_KEY_ARG) -o $$@
endef

# host-sim's board key (hal_image_sim.c): the same key as the boards'
$(eval $(call boot_key_header,$(HOST)))
CFLAGS_host-sim += -I$(HOST)/key
$(HOST)/obj/host-sim/hal/hal_image_sim.o: $(HOST)/key/boot_key_gen.h
