# tests/firmware/: the firmware's control loop on host-sim (its accuracy figures),
# the configuration store, the generated coefficients, the run-time check
# of Frama-C EVA's state invariants (test_bounds: the ACSL bounds of the tick
# path hold with a margin in the worst cases; tests/analysis/eva-alarms.txt),
# the firmware's assertions (test_assert: a broken precondition aborts at
# its site), and the regression scenarios.

SIM_TESTS := firmware/test_control firmware/test_drive firmware/test_config_store firmware/test_recipe_store firmware/test_coeffs firmware/test_safety firmware/test_watchdog \
             firmware/test_sensor firmware/test_transport_fw firmware/test_part_paths firmware/test_bounds \
             firmware/test_sweep \
             firmware/test_resonance firmware/test_regulator \
             firmware/test_coeff_set firmware/test_coeff_store firmware/test_coeff_fit \
             firmware/test_commissioned firmware/test_assert firmware/test_track firmware/test_io \
             firmware/test_track_control firmware/test_gate
SIM_TEST_BINS := $(SIM_TESTS:%=$(TEST_BIN)/%)

# test_commissioned: commissioning in process (commission_sim.c: sweep,
# fit, blob, upload, activation by CAN frames), then the closed-loop and
# tracking checks on every test plant.
# (An extra prerequisite: the pattern rule links the objects before the libraries.)
$(TEST_BIN)/firmware/test_commissioned: $(HOST)/obj/tests/firmware/commission_sim.o

$(SIM_TEST_BINS): $(TEST_BIN)/%: $(HOST)/obj/tests/%.o $(FEEDERCTL_LIB) $(SIM_LIBS)
	@mkdir -p $(@D)
	$(HOST_CC) $(LINK_INPUTS) -lcmocka $(MODEL_LDLIBS) -o $@

TEST_PROGRAMS += $(SIM_TEST_BINS)
TEST_SCRIPTS += tests/cli/test_host_sim.sh tests/scenarios/run-scenarios.sh

# make soak-noise: the sensor's noise check at 5 LSB, 600 s of feeder time
# at every grid point (test_sensor's test_noise_soak; make test runs it for
# 5 s per point). About 1 min of CPU (10 800 s of feeder time).
.PHONY: soak-noise
soak-noise: $(TEST_BIN)/firmware/test_sensor
	TEST_FILTER=test_noise_soak SENSOR_SOAK_S=600 $<

# make bench: the tick on the host and host-sim against real time.
BENCH_SIM := $(HOST)/bench/bench_sim
$(BENCH_SIM): $(HOST)/obj/tests/bench/bench_sim.o $(SIM_LIBS)
	@mkdir -p $(@D)
	$(HOST_CC) $(LINK_INPUTS) $(MODEL_LDLIBS) -o $@

.PHONY: bench-sim
bench-sim: $(BENCH_SIM)
	$(BENCH_SIM)

# make bench-gate: the gates' figures on the restitution-0.6 feeder alone
# (tests/firmware/test_gate.c with GATE_SOAK=1: 90 s and two more points,
# set-rate 20/min, each asserted within 3 %; ~4.5 s of CPU).
.PHONY: bench-gate
bench-gate: $(TEST_BIN)/firmware/test_gate
	GATE_SOAK=1 $(TEST_BIN)/firmware/test_gate

BENCH_TARGETS += bench-sim bench-cm4 bench-gate

# test_bounds_sets: 1000 random accepted coefficient sets on host-sim, the
# firmware (every layer) built with UBSan: signed overflow or any other
# undefined behaviour aborts the test (-fno-sanitize-recover). Without -g
# (TEST_DEBUG): UBSan's report names the file, line and column from its own
# data, not from the debug information.
UBSAN_FLAGS := -fsanitize=undefined,signed-integer-overflow -fno-sanitize-recover=all
UBSAN_OBJ := $(HOST)/ubsan
UBSAN_FW_OBJ := $(FIRMWARE_LIB_SRC:%.c=$(UBSAN_OBJ)/%.o)
BOUNDS_SETS_TEST := $(TEST_BIN)/firmware/test_bounds_sets
$(UBSAN_FW_OBJ): $(FW_HOST_GEN)
$(UBSAN_OBJ)/tests/%.o: tests/%.c
	@mkdir -p $(@D)
	$(HOST_CC) $(TEST_CFLAGS) $(UBSAN_FLAGS) -c $< -o $@
$(UBSAN_OBJ)/firmware/%.o: firmware/%.c
	@mkdir -p $(@D)
	$(HOST_CC) $(filter-out -g,$(HOST_CFLAGS)) $(TEST_DEBUG) $(CFLAGS_firmware) $(UBSAN_FLAGS) -c $< -o $@
# the sanitised objects first: the archives' own copies of them are never pulled
$(BOUNDS_SETS_TEST): $(UBSAN_OBJ)/tests/firmware/test_bounds_sets.o $(UBSAN_FW_OBJ) $(SIM_LIBS)
	@mkdir -p $(@D)
	$(HOST_CC) $(UBSAN_FLAGS) $(LINK_INPUTS) -lcmocka $(MODEL_LDLIBS) -o $@
TEST_PROGRAMS += $(BOUNDS_SETS_TEST)
