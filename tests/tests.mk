# tests/: unit and regression tests (cmocka), CLI and end-to-end scripts.
#
# Every C test is one program tests/<kind>/test_<name>.c linked with the
# libraries it names below; `make test` builds them all and runs each.

TEST_CFLAGS := -std=c11 -D_XOPEN_SOURCE=700 -I. -O2 $(TEST_DEBUG) $(WARN) -Wno-missing-prototypes -MMD -MP
TEST_BIN := $(HOST)/tests

$(HOST)/obj/tests/%.o: tests/%.c
	@mkdir -p $(@D)
	$(HOST_CC) $(TEST_CFLAGS) -c $< -o $@

# The fuzzers (libFuzzer with ASan and UBSan: tests/protocol/fuzz_protocol.c,
# fuzz_boot.c, tests/crypto/fuzz_ed25519.c, tests/can/fuzz_slcan.c): each
# source compiled once, into $(FUZZ_OBJ), for every fuzzer that links it
# (the firmware's codecs, transfer, image and crypto were compiled by two
# or three of them, each in one serial clang call), the -fsanitize=fuzzer
# link in each fragment. One flag set for all, so one ignorelist
# (tests/protocol/fuzz-ubsan-ignore.txt) for all.
FUZZ_CC ?= clang
FUZZ_OBJ := $(HOST)/fuzz/obj
FUZZ_IGNORE := tests/protocol/fuzz-ubsan-ignore.txt
FUZZ_LDFLAGS := -fsanitize=fuzzer,address,undefined
FUZZ_CFLAGS := -std=c11 -D_POSIX_C_SOURCE=200809L -g -O1 -fsanitize=fuzzer-no-link,address,undefined \
               -fno-sanitize-recover=all -fsanitize-ignorelist=$(FUZZ_IGNORE) $(WARN) -Wno-missing-prototypes \
               -I. -I$(HOST)/gen -I$(HOST)/key -MMD -MP
$(FUZZ_OBJ)/%.o: %.c $(FUZZ_IGNORE) | $(FW_HOST_GEN) $(HOST)/key/boot_key_gen.h
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -c $< -o $@

# model tests
MODEL_TESTS := model/test_modeshape model/test_beam model/test_transport model/test_follow model/test_params model/test_fit regression/test_paper
MODEL_TEST_BINS := $(MODEL_TESTS:%=$(TEST_BIN)/%)
$(MODEL_TEST_BINS): $(TEST_BIN)/%: $(HOST)/obj/tests/%.o $(MODEL_LIB)
	@mkdir -p $(@D)
	$(HOST_CC) $^ -lcmocka -lquadmath $(MODEL_LDLIBS) -o $@

TEST_PROGRAMS += $(MODEL_TEST_BINS)

# the fit against host-sim's plant (the sweep as host-sim measures it)
FIT_SIM_TEST := $(TEST_BIN)/model/test_fit_sim
$(FIT_SIM_TEST): $(HOST)/obj/tests/model/test_fit_sim.o $(PLANT_LIB) $(MODEL_LIB)
	@mkdir -p $(@D)
	$(HOST_CC) $^ -lcmocka $(MODEL_LDLIBS) -o $@
TEST_PROGRAMS += $(FIT_SIM_TEST)
TEST_SCRIPTS += tests/cli/test_feeder_model.sh tests/cli/test_install_deps.sh
# the documents true to the tree (paths, links, make targets, the packages table)
TEST_SCRIPTS += tests/cli/test_docs.py

# feederctl's command table in process (its objects but main), and the
# program's refusals for every command it lists
FEEDERCTL_TABLE_TEST := $(TEST_BIN)/cli/test_feederctl_table
$(FEEDERCTL_TABLE_TEST): $(HOST)/obj/tests/cli/test_feederctl_table.o $(FEEDERCTL_CMD_OBJ) $(FEEDERCTL_LIBS)
	@mkdir -p $(@D)
	$(HOST_CC) $(LINK_INPUTS) -lcmocka $(MODEL_LDLIBS) $(HOST_LDLIBS) -o $@
TEST_PROGRAMS += $(FEEDERCTL_TABLE_TEST)
TEST_SCRIPTS += tests/cli/test_feederctl.sh

# The rules that run them (test, test-programs) are in the top-level
# Makefile, after every fragment has added its programs.
