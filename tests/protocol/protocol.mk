# tests/protocol/: the CAN protocol (firmware/app/protocol.c, firmware/proto/feeder.dbc).
# Included by tests/e2e/e2e.mk (after the firmware, host-sim and CAN
# fragments, whose variables it uses).
#
#   test_protocol*     cmocka: the codec (_codec), the handler and its rejects, the
#                      command timeout, bus-off and periods (_link), Diag (_diag),
#                      the serial pages and NodeAssign (_serial)
#   test_transfer*     cmocka: the block transfer (firmware/proto/transfer.c, its frames;
#                      _host: host-sim/feederctl/transfer_host.c in process)
#   proto-tool         the firmware's codec as a filter, for test_dbc.py
#   test_dbc.py        the DBC in canmatrix against the firmware's codec
#   fuzz_protocol      libFuzzer + ASan + UBSan on the frame handler
#                      (fuzz-protocol.sh: short in make test; make fuzz-protocol
#                      FUZZ_SECONDS=N, part of make fuzz)
#   bench_protocol     make bench: command-to-applied latency, bus load
#   bench_transfer     make bench: the block transfer's throughput at 500 kbit/s
#                      on a modelled bus (virtual time); bench-transfer-bridge.sh:
#                      the same through host-sim's paced bridge, in real time
#
# Debian packages: libcmocka-dev, python3-canmatrix, clang, libclang-rt-14-dev.

PROTO_BIN := $(HOST)/tests/protocol
PROTO_SIM_LIBS := $(FEEDERCTL_LIB) $(SIM_LIBS)

# the protocol's tests, one program per concern (tests/protocol/proto_sim.h
# their common part)
PROTO_TESTS := $(addprefix $(PROTO_BIN)/,test_protocol_codec test_protocol test_protocol_link test_protocol_diag \
                                          test_protocol_serial)
$(PROTO_TESTS): $(PROTO_BIN)/%: $(HOST)/obj/tests/protocol/%.o $(PROTO_SIM_LIBS)
	@mkdir -p $(@D)
	$(HOST_CC) $(LINK_INPUTS) -lcmocka $(MODEL_LDLIBS) -o $@

# the block transfer: the firmware's side, the host's (tests/protocol/transfer_sim.h)
PROTO_TRANSFER_TESTS := $(PROTO_BIN)/test_transfer $(PROTO_BIN)/test_transfer_host
$(PROTO_TRANSFER_TESTS): $(PROTO_BIN)/%: $(HOST)/obj/tests/protocol/%.o $(SCRATCH_SINK_OBJ) $(PROTO_SIM_LIBS)
	@mkdir -p $(@D)
	$(HOST_CC) $(LINK_INPUTS) -lcmocka $(MODEL_LDLIBS) -o $@

# the firmware update on host-sim's image slots
PROTO_UPDATE_TEST := $(PROTO_BIN)/test_update
$(PROTO_UPDATE_TEST): $(HOST)/obj/tests/protocol/test_update.o $(PROTO_SIM_LIBS)
	@mkdir -p $(@D)
	$(HOST_CC) $(LINK_INPUTS) -lcmocka -lcrypto $(MODEL_LDLIBS) -o $@

PROTO_TOOL := $(PROTO_BIN)/proto-tool
$(PROTO_TOOL): $(HOST)/obj/tests/protocol/proto_tool.o $(FEEDERCTL_LIB) $(FIRMWARE_HOST_LIB) $(SIMHAL_LIB) \
               $(FW_BOOT_HOST_LIB) $(FW_BASE_HOST_LIB) $(FW_ASSERT_HOST_LIB)
	@mkdir -p $(@D)
	$(HOST_CC) $(LINK_INPUTS) -o $@

# libFuzzer: the portable firmware and host-sim's HAL, built with clang.
FUZZ_CC ?= clang
FUZZ_PROTOCOL := $(HOST)/fuzz/fuzz_protocol
FUZZ_PROTOCOL_SRC := tests/protocol/fuzz_protocol.c host-sim/hal/hal_sim.c host-sim/hal/hal_image_sim.c \
                     host-sim/hal/fw_assert_host.c firmware/boot/common/image.c \
                     $(FIRMWARE_LIB_SRC)
FUZZ_SECONDS ?= 300
# (its objects: tests/tests.mk's FUZZ_OBJ rule, with the ignorelist
# FUZZ_IGNORE = tests/protocol/fuzz-ubsan-ignore.txt)
$(FUZZ_PROTOCOL): $(FUZZ_PROTOCOL_SRC:%.c=$(FUZZ_OBJ)/%.o)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_LDFLAGS) $^ -o $@

.PHONY: fuzz-protocol
fuzz-protocol: $(FUZZ_PROTOCOL)
	tests/protocol/fuzz-protocol.sh --seconds $(FUZZ_SECONDS)
FUZZ_TARGETS += fuzz-protocol
fuzz: fuzz-protocol

# make bench
BENCH_PROTOCOL := $(HOST)/bench/bench_protocol
$(BENCH_PROTOCOL): $(HOST)/obj/tests/protocol/bench_protocol.o $(PROTO_SIM_LIBS) $(CANPORT_LIB)
	@mkdir -p $(@D)
	$(HOST_CC) $(LINK_INPUTS) $(MODEL_LDLIBS) -o $@

.PHONY: bench-protocol
bench-protocol: $(BENCH_PROTOCOL)
	$(BENCH_PROTOCOL)
BENCH_TARGETS += bench-protocol

BENCH_TRANSFER := $(HOST)/bench/bench_transfer
$(BENCH_TRANSFER): $(HOST)/obj/tests/protocol/bench_transfer.o $(SCRATCH_SINK_OBJ) $(PROTO_SIM_LIBS) $(CANPORT_LIB)
	@mkdir -p $(@D)
	$(HOST_CC) $(LINK_INPUTS) $(MODEL_LDLIBS) -o $@

.PHONY: bench-transfer
bench-transfer: $(BENCH_TRANSFER)
	$(BENCH_TRANSFER)
BENCH_TARGETS += bench-transfer

.PHONY: bench-transfer-bridge
bench-transfer-bridge: $(HOST_SIM) $(FEEDERCTL)
	tests/protocol/bench-transfer-bridge.sh
BENCH_TARGETS += bench-transfer-bridge

TEST_PROGRAMS += $(PROTO_TESTS) $(PROTO_TRANSFER_TESTS) $(PROTO_UPDATE_TEST)
TEST_SCRIPTS += tests/protocol/test_dbc.py tests/protocol/fuzz-protocol.sh
test-programs: $(PROTO_TOOL) $(FUZZ_PROTOCOL)
