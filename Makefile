# The piezo part-feeder: model, firmware, host simulator, boards, tests.
#
#   make                      host tools into build/host/
#   make sim                  the firmware on the simulated feeder (the main job)
#   make test                 every test (unit, property, regression, end-to-end)
#   make bench                benchmark figures
#   make plots                PNG plots into build/plots/
#   make firmware BOARD=...   a board image into build/BOARD/
#   make flash BOARD=...      flash it (OpenOCD + ST-Link)
#   make qemu                 boot the emulated board
#   make twin BOARD=...       run the board's image in its register-level twin
#   make fuzz                 longer fuzzing runs
#
# make sim and make test first install the missing Debian packages
# (.ci/install-deps.sh; NO_DEPS=1 skips that).
#
# Non-recursive: each directory adds its rules through a .mk fragment.

.DEFAULT_GOAL := all
.DELETE_ON_ERROR:
.SUFFIXES:

# make sim / make test on a fresh Debian 12 machine: first install the
# packages they need (.ci/install-deps.sh: one dpkg-query when all are
# there). Run while the Makefile is read, so before anything is compiled
# even under -j. NO_DEPS=1 skips it.
ifeq ($(NO_DEPS),)
ifneq ($(filter sim test,$(MAKECMDGOALS)),)
DEPS_RC := $(shell .ci/install-deps.sh >&2; echo $$?)
ifneq ($(DEPS_RC),0)
$(error the Debian packages are missing (see above); NO_DEPS=1 skips this check)
endif
endif
endif

BUILD := build
HOST := $(BUILD)/host
HOST_CC ?= gcc

# Host C: C11 with POSIX, strict warnings.
WARN := -Wall -Wextra -Werror -Wshadow -Wconversion -Wno-sign-conversion -Wstrict-prototypes \
        -Wmissing-prototypes -Wformat=2 -Wundef
# -I.: every include is written from the repository root ("firmware/base/fixed.h").
HOST_CFLAGS := -std=c11 -D_POSIX_C_SOURCE=200809L -I. -O2 -g $(WARN) -MMD -MP
# The test programs' own objects (tests/*.c, the boards' drivers built for
# their tests, the UBSan firmware) without debug information: nobody runs
# them under a debugger in make test, and -g is a third of their compile
# time (tests/firmware/test_commissioned.c: 0.37 CPU s with -g, 0.24
# without). TEST_DEBUG=-g puts it back (rebuild the objects: make clean).
# The programs users run (build/host/host-sim, feederctl, feeder-model,
# mkimage, twin) and the libraries they share with the tests keep -g.
TEST_DEBUG ?=
HOST_LDLIBS := -lm
# A program's linker inputs: its objects, then its archives in the order of
# its prerequisites. Each archive calls only the ones after it (the layers,
# host-sim/host-sim.mk), so no group is needed and a call back fails the link.
LINK_INPUTS = $(filter-out %.a,$^) $(filter %.a,$^)

$(HOST)/obj/%.o: %.c
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) $(CFLAGS_$(firstword $(subst /, ,$*))) -c $< -o $@

# Every fragment is required (include: a missing one fails). The libraries'
# fragments first, as their variables name the prerequisites of the rules
# below them (make test runs the tests in the order of their costs:
# tests/lib/run-tests.py).
include model/model.mk
include model/plots/plots.mk
include firmware/firmware.mk
include host-sim/host-sim.mk
include host-sim/mkimage/mkimage.mk
include tests/tests.mk
include tests/bench/bench.mk
include tests/vm/vm.mk
include host-sim/can/can.mk
include boards/boards.mk
include host-sim/twin/twin.mk
include tests/boot/boot.mk
include tests/e2e/e2e.mk
include tests/firmware/firmware-tests.mk
include tests/analysis/analysis.mk
include tests/crypto/crypto.mk

.PHONY: all bench plots sim clean
all: $(HOST_TOOLS)

plots: $(PLOT_TARGETS)
	@echo "plots in $(PLOTS)/:"; ls $(PLOTS)/*.png

bench: $(BENCH_TARGETS)

sim: $(SIM_DEPS)
	$(SIM_CMD)

clean:
	rm -rf $(BUILD)

# ---- the test suite (after every fragment has added to TEST_PROGRAMS and
# TEST_SCRIPTS). tests/lib/run-tests.py runs them TEST_JOBS cores' worth at
# once (default: the machine's), the longest first (costs: the last run's,
# $(BUILD)/test-costs.txt, else tests/lib/test-costs.txt), each one's output
# in $(BUILD)/test-logs/ and printed if it failed; then the times sorted,
# per group, and "N passed, N failed". TESTS=... runs only those.
.PHONY: test test-programs fuzz
test-programs: $(TEST_PROGRAMS) $(HOST_TOOLS)

TEST_JOBS ?=
TESTS ?= $(TEST_PROGRAMS) $(TEST_SCRIPTS)
test: test-programs
	@/usr/bin/python3 tests/lib/run-tests.py $(if $(TEST_JOBS),--jobs $(TEST_JOBS)) --log-dir $(BUILD)/test-logs \
	  --record $(BUILD)/test-costs.txt --costs tests/lib/test-costs.txt $(TESTS)

# make fuzz: the longer fuzzing runs of every fragment's FUZZ_TARGETS.
fuzz: $(FUZZ_TARGETS)

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)
