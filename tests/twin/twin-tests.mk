# tests/twin/twin-tests.mk - the twin's tests (included by host-sim/twin/twin.mk).
#
#   test_twin_models   each model's reset values and the reference manual's
#                      sequences, driven through the chip's bus as a CPU would
#   test_twin_core     the Cortex-M4's exception entry/return, tail-chaining,
#                      priorities, BASEPRI/PRIMASK, SysTick, DWT, a fault: a
#                      small ARM program (cm4_selftest.c) run in the twin
#   test_twin_feeder   the shipped image (flash-all.hex) end to end over CAN;
#                      signed updates, the security counter raised by the
#                      bootloader when the application's raise failed
#   test-twin-tcp.sh   build/host/twin on SLCAN-TCP: feederctl and python-can
#   test-twin-coverage.sh  the share of the image's functions and lines the
#                      feeder test executed; every driver function
# make bench: bench-twin (tests/twin/bench_twin.c).

TWIN_TEST_BIN := $(HOST)/tests/twin
# in link order: the host's transfer sender (the update tests), the twin,
# host-sim with its firmware (the Status compared against it), the transports
TWIN_TEST_LIBS := $(FEEDERCTL_LIB) $(TWIN_LIB) $(SIM_LIBS) $(CANPORT_LIB)
TWIN_HOST_OBJ := $(HOST)/obj/tests/twin/twin_host.o

$(HOST)/obj/tests/twin/%.o: tests/twin/%.c $(FW_HOST_GEN)
	@mkdir -p $(@D)
	$(HOST_CC) $(TEST_CFLAGS) -I$(HOST)/gen -c $< -o $@

# one file per peripheral group on the fixture of twin_models.h
TWIN_MODELS_OBJ := $(addprefix $(HOST)/obj/tests/twin/, test_twin_models.o twin_models.o models_rcc.o \
                   models_flash.o models_iwdg.o models_gpio.o models_tim.o models_adc.o models_can.o models_core.o)
TWIN_MODELS_TEST := $(TWIN_TEST_BIN)/test_twin_models
$(TWIN_MODELS_TEST): $(TWIN_MODELS_OBJ) $(TWIN_TEST_LIBS)
	@mkdir -p $(@D)
	$(HOST_CC) $(LINK_INPUTS) -lcmocka $(TWIN_LDLIBS) -o $@

TWIN_FEEDER_TEST := $(TWIN_TEST_BIN)/test_twin_feeder
# the scenarios in groups (feeder_<group>.c) on the fixture of twin_feeder.h
TWIN_FEEDER_OBJ := $(addprefix $(HOST)/obj/tests/twin/, test_twin_feeder.o twin_feeder.o feeder_drive.o \
                   feeder_store.o feeder_faults.o feeder_io.o)
$(TWIN_FEEDER_TEST): $(TWIN_FEEDER_OBJ) $(TWIN_HOST_OBJ) $(TWIN_TEST_LIBS)
	@mkdir -p $(@D)
	$(HOST_CC) $(LINK_INPUTS) -lcmocka $(TWIN_LDLIBS) -o $@

# The core's self-test: a bare Cortex-M4 program of its own (no firmware).
TWIN_SELFTEST_ELF := $(TWIN_TEST_BIN)/cm4_selftest.elf
TWIN_SELFTEST_HEX := $(TWIN_TEST_BIN)/cm4_selftest.hex
$(TWIN_SELFTEST_ELF): tests/twin/cm4_selftest.c tests/twin/cm4_selftest.ld
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CORTEX_M4) -std=c11 -ffreestanding -O1 -g $(WARN) -Wno-missing-prototypes -nostdlib \
	    -nostartfiles -Wl,--gc-sections -T tests/twin/cm4_selftest.ld $< -o $@
$(TWIN_SELFTEST_HEX): $(TWIN_SELFTEST_ELF)
	$(ARM_OBJCOPY) -O ihex $< $@
TWIN_CORE_TEST := $(TWIN_TEST_BIN)/test_twin_core
$(TWIN_CORE_TEST): $(HOST)/obj/tests/twin/test_twin_core.o $(TWIN_TEST_LIBS) | $(TWIN_SELFTEST_HEX)
	@mkdir -p $(@D)
	$(HOST_CC) $(LINK_INPUTS) -lcmocka $(TWIN_LDLIBS) -o $@

# The update test's new version: the same firmware as VERSION=1.0.1, built
# by the board's own rules into its own directory (after the default
# build: they share the generated coefficients). Its slot-B image only
# (feeder-b.elf and .bin), which is all the twin's tests and bench use: not
# make firmware's slot A, bootloader and hex files (101 compiles and three
# LTO links against 68 and one).
TWIN_V101 := $(BUILD)/twin-v101
.PHONY: twin-v101
twin-v101: $(F405_IMAGES)
	+@$(MAKE) --no-print-directory BOARD=stm32f405-feeder VERSION=1.0.1 FW_OUT=$(TWIN_V101) $(TWIN_V101)/feeder-b.bin >/dev/null

# and that image signed again with security counter 1 (the counter's test)
$(TWIN_V101)/feeder-b-counter1.bin: twin-v101 $(MKIMAGE)
	$(MKIMAGE) resign $(TWIN_V101)/feeder-b.bin --key $(SIGN_KEY) --counter 1 -o $@

TWIN_TESTS := $(TWIN_MODELS_TEST) $(TWIN_CORE_TEST) $(TWIN_FEEDER_TEST)
# test_twin_feeder runs inside test-twin-coverage.sh, which reads the
# executed flash it writes: as two tests of the runner the coverage check
# could start before the scenarios had written it (a race the runner's
# order only made unlikely)
TEST_PROGRAMS += $(TWIN_MODELS_TEST) $(TWIN_CORE_TEST)
TEST_SCRIPTS += tests/twin/test-twin-tcp.sh tests/twin/test-twin-coverage.sh
test-programs: $(TWIN_FEEDER_TEST) $(F405_IMAGES) twin-v101 $(TWIN_V101)/feeder-b-counter1.bin $(TWIN) \
               $(TWIN_SELFTEST_HEX)

.PHONY: test-twin
test-twin: $(TWIN_TESTS) $(F405_IMAGES) twin-v101 $(TWIN) $(HOST_TOOLS)
	@pass=0; fail=0; for t in $(TWIN_MODELS_TEST) $(TWIN_CORE_TEST) tests/twin/test-twin-tcp.sh tests/twin/test-twin-coverage.sh; do \
	  echo "== $$t"; if $$t; then pass=$$((pass+1)); else fail=$$((fail+1)); fi; done; \
	echo "twin: $$pass passed, $$fail failed"; [ $$fail -eq 0 ]

# ---- make bench ----
BENCH_TWIN := $(HOST)/bench/bench_twin
$(BENCH_TWIN): $(HOST)/obj/tests/twin/bench_twin.o $(TWIN_HOST_OBJ) $(TWIN_TEST_LIBS)
	@mkdir -p $(@D)
	$(HOST_CC) $(LINK_INPUTS) $(TWIN_LDLIBS) -o $@
.PHONY: bench-twin
bench-twin: $(BENCH_TWIN) $(F405_IMAGES) twin-v101
	$(BENCH_TWIN)
BENCH_TARGETS += bench-twin
