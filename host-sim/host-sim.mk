# host-sim/: the simulated board and its programs. Each folder is an archive
# of its own, and the programs link them in the order below, in which no
# archive calls one before it (so no --start-group; a call back would fail
# the link):
#
#   host-sim/feederctl/  $(FEEDERCTL_LIB)  libfeederctl.a: the host's side of the
#                        protocol (names, the parameters by name, the block
#                        transfer's sender); and the feederctl program
#   host-sim/plant/      $(PLANT_LIB)      libplant.a: the simulated feeder (plant),
#                        the loop that runs the firmware on it (sim), the
#                        scenario files, the coefficients computed at run time
#   (the firmware)       $(FIRMWARE_HOST_LIB) (firmware/firmware.mk)
#   host-sim/hal/        $(SIMHAL_LIB)     libsimhal.a: hal/ on the simulated board
#   (the firmware's boot/common and base archives, then libcanport.a and
#   libfeedermodel.a)
#   host-sim/hal/fw_assert_host.c  $(FW_ASSERT_HOST_LIB)  libfwassert.a: the
#                        host's fw_assert_failed (print, abort), last in every
#                        program that links firmware code
#   host-sim/            the host-sim program: main.c, its bus bridge
#                        (can_bridge.c, --can) and its RAM transfer target
#                        (scratch_sink.c)
#   host-sim/can/        the CAN transports (can.mk)
#   host-sim/mkimage/    the image tool (mkimage.mk)
#
# feederctl links neither the simulated HAL nor the firmware: only the
# firmware's codec (firmware/proto/, FW_PROTO_CODEC_SRC), CRC-32 and the
# bootloader's image header parser (boot/common).

CFLAGS_host-sim := -I$(HOST)/gen

SIMHAL_SRC := host-sim/hal/hal_sim.c host-sim/hal/hal_image_sim.c
SIMHAL_LIB := $(HOST)/libsimhal.a
PLANT_SRC := host-sim/plant/plant.c host-sim/plant/sim.c host-sim/plant/scenario.c host-sim/plant/coeffs_runtime.c \
             host-sim/plant/track.c
PLANT_LIB := $(HOST)/libplant.a
FEEDERCTL_LIB_SRC := host-sim/feederctl/names.c host-sim/feederctl/param_names.c host-sim/feederctl/transfer_host.c
FEEDERCTL_LIB := $(HOST)/libfeederctl.a
# every host-sim source in an archive (the analysis takes the list)
HOSTSIM_SRC := $(SIMHAL_SRC) $(PLANT_SRC) $(FEEDERCTL_LIB_SRC) host-sim/hal/fw_assert_host.c

$(HOSTSIM_SRC:%.c=$(HOST)/obj/%.o): $(FW_HOST_GEN)
$(SIMHAL_LIB): $(SIMHAL_SRC:%.c=$(HOST)/obj/%.o)
$(PLANT_LIB): $(PLANT_SRC:%.c=$(HOST)/obj/%.o)
$(FEEDERCTL_LIB): $(FEEDERCTL_LIB_SRC:%.c=$(HOST)/obj/%.o)
FW_ASSERT_HOST_LIB := $(HOST)/libfwassert.a
$(FW_ASSERT_HOST_LIB): $(HOST)/obj/host-sim/hal/fw_assert_host.o
$(SIMHAL_LIB) $(PLANT_LIB) $(FEEDERCTL_LIB) $(FW_ASSERT_HOST_LIB):
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^

# The simulated board with its firmware, in link order (after a program's
# objects and $(FEEDERCTL_LIB) if it needs the names): what host-sim, the
# firmware's tests and the benchmarks link.
SIM_LIBS := $(PLANT_LIB) $(FIRMWARE_HOST_LIB) $(SIMHAL_LIB) $(FW_BOOT_HOST_LIB) $(FW_BASE_HOST_LIB) $(MODEL_LIB) \
            $(FW_ASSERT_HOST_LIB)
# host-sim's RAM transfer target, for the tests of the block transfer too
SCRATCH_SINK_OBJ := $(HOST)/obj/host-sim/scratch_sink.o

# libcanport.a by its path: can.mk (CANPORT_LIB) is included after this file.
HOST_SIM := $(HOST)/host-sim
HOSTSIM_MAIN_SRC := $(addprefix host-sim/,main.c scenario_run.c scenario_expect.c can_run.c run_report.c can_bridge.c \
                                             machine.c nodes.c)
HOSTSIM_MAIN_OBJ := $(HOSTSIM_MAIN_SRC:%.c=$(HOST)/obj/%.o) $(SCRATCH_SINK_OBJ)
$(HOSTSIM_MAIN_OBJ): $(FW_HOST_GEN)
$(HOST_SIM): $(HOSTSIM_MAIN_OBJ) $(FEEDERCTL_LIB) $(SIM_LIBS) $(HOST)/libcanport.a
	$(HOST_CC) $(LINK_INPUTS) $(MODEL_LDLIBS) -o $@

# feederctl: a command table (commands.c) and one file per command group
# (cmd_*.c) over its shared pieces (options, session, request, output,
# files, ...); the firmware's own codec (FW_PROTO_CODEC_SRC), names
# and parameters, the transports, the CRC-32, the bootloader's image header
# parser (update files); commission and calibrate-speed fit and generate the
# coefficient set in process (libfeedermodel, GSL). FEEDERCTL_CMD_OBJ, all
# but its main, is what the table's test links.
FEEDERCTL := $(HOST)/feederctl
FEEDERCTL_MAIN_SRC := host-sim/feederctl/feederctl.c
FEEDERCTL_SRC := $(addprefix host-sim/feederctl/,commands.c help.c options.c session.c request.c output.c exit_status.c \
                   files.c wire_names.c slots.c upload.c sweep_client.c update_load.c coeff_gen.c \
                   cmd_drive.c cmd_status.c cmd_monitor.c cmd_info.c cmd_param.c cmd_sweep.c cmd_commission.c \
                   cmd_calibrate.c cmd_coeffs.c cmd_transfer.c cmd_flash.c cmd_recipe.c recipe_client.c \
                   cmd_backup.c backup_file.c json_in.c explain.c bus_scan.c cmd_nodes.c)
PROTO_CODEC_OBJ := $(FW_PROTO_CODEC_SRC:%.c=$(HOST)/obj/%.o)
FEEDERCTL_CMD_OBJ := $(FEEDERCTL_SRC:%.c=$(HOST)/obj/%.o) $(PROTO_CODEC_OBJ)
FEEDERCTL_OBJ := $(FEEDERCTL_MAIN_SRC:%.c=$(HOST)/obj/%.o) $(FEEDERCTL_CMD_OBJ)
FEEDERCTL_LIBS := $(FEEDERCTL_LIB) $(HOST)/libcanport.a $(FW_BOOT_HOST_LIB) $(FW_BASE_HOST_LIB) $(MODEL_LIB) \
                  $(FW_ASSERT_HOST_LIB)
# (coeff_gen.c: the built-in set's speed table, from the generated header)
$(HOST)/obj/host-sim/feederctl/coeff_gen.o: $(FW_HOST_GEN)
$(FEEDERCTL): $(FEEDERCTL_OBJ) $(FEEDERCTL_LIBS)
	$(HOST_CC) $(LINK_INPUTS) $(MODEL_LDLIBS) $(HOST_LDLIBS) -o $@

HOST_TOOLS += $(HOST_SIM) $(FEEDERCTL)

# make sim (the README's main job): the firmware on host-sim crosses the
# 34 mm platform at 150 V / 250 Hz; summary beside the paper, and a plot.
SIM_DEPS := $(HOST_SIM) $(FEEDER_MODEL)
SIM_CMD := host-sim/make-sim.sh $(BUILD)

# make flash BOARD=B VIA=can:TRANSPORT (boards/boards.mk's hook):
# feederctl flash with the board's update file, to node FLASH_NODE (1).
FLASH_NODE ?= 1
BOARD_FLASH_VIA = $(if $(filter can:%,$(VIA)),$(MAKE) --no-print-directory $(FEEDERCTL) && \
                  $(FEEDERCTL) --can $(patsubst can:%,%,$(VIA)) --node $(FLASH_NODE) flash $(BUILD)/$(BOARD)/feeder.update,\
                  echo "make flash: VIA=$(VIA): expected can:TRANSPORT (can:socketcan:can0, can:slcan-tcp:HOST:PORT, can:slcan-pty:PATH)" >&2; exit 2)
