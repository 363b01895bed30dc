# host-sim/twin/twin.mk - the register-level twin of the stm32f405-feeder
# board (included by the top-level Makefile).
#
#   make twin BOARD=stm32f405-feeder [VERSION=x.y.z] [PORT=N]
#       builds the board's images as `make firmware` does and runs
#       flash-all.hex (bootloader and slot A) in the twin, real-time paced,
#       bxCAN served as SLCAN on 127.0.0.1:PORT (7011); the flash persists
#       between runs in build/BOARD/twin-flash.bin (TWIN_FLASH=none: a
#       blank chip each time). TWIN_ARGS adds options (build/host/twin
#       --help-free usage: host-sim/twin/twin_main.c).
#   make test       the twin's tests (tests/twin/, below)
#   make bench      bench-twin: cycles per tick, CPU share, boot and update times
#
# Debian packages: libunicorn-dev (the CPU), libcapstone-dev (instruction
# decoding for the cycle model and the stop's PC).

TWIN_DIR := host-sim/twin
TWIN_LIB_SRC := $(addprefix $(TWIN_DIR)/, twin.c twin_hooks.c twin_exc.c twin_decode.c twin_snapshot.c twin_load.c \
                twin_mcu.c twin_rcc.c twin_flash.c twin_iwdg.c twin_gpio.c twin_exti.c \
                twin_tim.c twin_adc.c twin_can.c twin_can_frames.c twin_can_bus.c twin_core.c twin_hex.c twin_board.c)
TWIN_LIB_OBJ := $(TWIN_LIB_SRC:%.c=$(HOST)/obj/%.o)
TWIN_LIB := $(HOST)/libtwin.a
TWIN := $(HOST)/twin
TWIN_LDLIBS := -lunicorn -lcapstone $(MODEL_LDLIBS)
# The plant (host-sim's, through host-sim/plant/plant.h), the CAN transports,
# the model, in link order (each archive calls only the ones after it).
TWIN_DEPS := $(PLANT_LIB) $(CANPORT_LIB) $(MODEL_LIB)

$(TWIN_LIB_OBJ): $(FW_HOST_GEN)
$(TWIN_LIB): $(TWIN_LIB_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^

$(TWIN): $(HOST)/obj/$(TWIN_DIR)/twin_main.o $(TWIN_LIB) $(TWIN_DEPS)
	$(HOST_CC) $(LINK_INPUTS) $(TWIN_LDLIBS) -o $@

HOST_TOOLS += $(TWIN)

# ---- make twin ----
TWIN_PORT ?= 7011
ifeq ($(origin PORT),command line)
TWIN_PORT := $(PORT)
endif
TWIN_FLASH ?= $(BUILD)/$(BOARD)/twin-flash.bin
TWIN_ARGS ?=
.PHONY: twin
twin: $(BOARD_IMAGES_$(BOARD)) $(TWIN)
	$(board_check)
	@if [ "$(BOARD)" != stm32f405-feeder ]; then \
	    echo "make twin: the twin models the stm32f405-feeder board only (BOARD=$(BOARD))" >&2; exit 2; fi
	$(TWIN) --hex $(BUILD)/$(BOARD)/flash-all.hex --port $(TWIN_PORT) \
	    $(if $(filter none,$(TWIN_FLASH)),,--flash-image $(TWIN_FLASH)) $(TWIN_ARGS)

include tests/twin/twin-tests.mk
