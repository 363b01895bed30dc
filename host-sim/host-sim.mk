# host-sim/: the Linux HAL with the simulated feeder, and its CLI.

HOSTSIM_SRC := host-sim/hal_sim.c host-sim/plant.c host-sim/sim.c host-sim/scenario.c host-sim/names.c \
               host-sim/coeffs_runtime.c
HOSTSIM_OBJ := $(HOSTSIM_SRC:%.c=$(HOST)/obj/%.o)
HOSTSIM_LIB := $(HOST)/libhostsim.a
HOST_SIM := $(HOST)/host-sim
CFLAGS_host-sim := -I$(HOST)/gen

$(HOSTSIM_OBJ): $(FW_HOST_GEN)
$(HOSTSIM_LIB): $(HOSTSIM_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^

$(HOST_SIM): $(HOST)/obj/host-sim/main.o $(HOSTSIM_LIB) $(FIRMWARE_HOST_LIB) $(MODEL_LIB)
	$(HOST_CC) $^ $(MODEL_LDLIBS) -o $@

HOST_TOOLS += $(HOST_SIM)
