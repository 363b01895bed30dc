# host-sim/can/: the host-side CAN transports (can_port.h: SocketCAN, SLCAN
# over TCP and over a pty), the SLCAN codec, and their tests.
#
#   $(CANPORT_LIB)     build/host/libcanport.a, for host-sim and feederctl
#   make test          runs the tests below (C programs, python-can, the VM)
#   make fuzz-slcan    a longer libFuzzer run on the SLCAN parser (FUZZ_SECONDS)
#
# Debian packages: libcmocka-dev (tests), python3-can (python-can test),
# clang + libclang-rt-14-dev (fuzzer), and for the VM test those named in
# tests/vm/README.md (qemu-system-x86, busybox-static, can-utils).

# _DEFAULT_SOURCE for the BSD socket/termios bits, _XOPEN_SOURCE for
# posix_openpt/grantpt/unlockpt/ptsname.
CAN_CFLAGS := $(HOST_CFLAGS) -D_DEFAULT_SOURCE -D_XOPEN_SOURCE=700

CAN_CODEC_SRC := host-sim/can/slcan.c host-sim/can/slcan_adapter.c
CAN_SRC := $(CAN_CODEC_SRC) host-sim/can/can_bits.c host-sim/can/can_port.c host-sim/can/can_socketcan.c \
           host-sim/can/can_slcan_stream.c host-sim/can/can_slcan_tcp.c host-sim/can/can_slcan_pty.c
CAN_OBJ := $(CAN_SRC:%.c=$(HOST)/obj/%.o)
CANPORT_LIB := $(HOST)/libcanport.a

# More specific than the top Makefile's $(HOST)/obj/%.o, so this one wins.
$(HOST)/obj/host-sim/can/%.o: host-sim/can/%.c
	@mkdir -p $(@D)
	$(HOST_CC) $(CAN_CFLAGS) -c $< -o $@

$(CANPORT_LIB): $(CAN_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^

# ---- tests ----------------------------------------------------------------
CAN_TEST_BIN := $(HOST)/tests/can

CAN_TESTS := $(CAN_TEST_BIN)/test_slcan $(CAN_TEST_BIN)/test_can_port $(CAN_TEST_BIN)/test_can_bits
$(CAN_TESTS): $(CAN_TEST_BIN)/%: $(HOST)/obj/tests/can/%.o $(CANPORT_LIB)
	@mkdir -p $(@D)
	$(HOST_CC) $^ -lcmocka -o $@

# The SLCAN-TCP echo server the python-can test talks to.
SLCAN_ECHO := $(CAN_TEST_BIN)/slcan-echo
$(SLCAN_ECHO): $(HOST)/obj/tests/can/slcan_echo.o $(CANPORT_LIB)
	@mkdir -p $(@D)
	$(HOST_CC) $^ -o $@

# The SocketCAN test program run inside the VM: static, so it needs no
# libraries there. glibc warns at link time that getaddrinfo (slcan-tcp,
# unused here) would need the shared NSS libraries at run time; that is
# the only linker warning and does not apply, so it is silenced.
CAN_VM_TEST := $(CAN_TEST_BIN)/can-vm-test
$(CAN_VM_TEST): $(HOST)/obj/tests/can/can_vm_test.o $(CANPORT_LIB)
	@mkdir -p $(@D)
	$(HOST_CC) -static $^ -Wl,--no-warnings -o $@

# ---- fuzzing ----------------------------------------------------------------
# libFuzzer + ASan + UBSan, built with clang from the codec's sources.
FUZZ_CC ?= clang
FUZZ_SLCAN := $(HOST)/fuzz/fuzz_slcan
FUZZ_SECONDS ?= 300
# (its objects: tests/tests.mk's FUZZ_OBJ rule)
$(FUZZ_SLCAN): $(addprefix $(FUZZ_OBJ)/,$(patsubst %.c,%.o,tests/can/fuzz_slcan.c $(CAN_CODEC_SRC)))
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_LDFLAGS) $^ -o $@

.PHONY: fuzz-slcan fuzz
fuzz-slcan: $(FUZZ_SLCAN)
	tests/can/fuzz-slcan.sh --seconds $(FUZZ_SECONDS)
FUZZ_TARGETS += fuzz-slcan
# `make fuzz` runs every FUZZ_TARGETS entry (a prerequisite-only rule: it
# combines with any other fragment's).
fuzz: fuzz-slcan

# ---- make test ------------------------------------------------------------
TEST_PROGRAMS += $(CAN_TESTS)
# (tests/can/test-socketcan-vm.sh's checks run in tests/e2e/test-socketcan-vm.sh's
# VM boot: one boot for both)
TEST_SCRIPTS += tests/can/fuzz-slcan.sh tests/can/test_python_can.py
# What the scripts above run, built before the tests start (not run directly).
test-programs: $(CAN_TESTS) $(SLCAN_ECHO) $(CAN_VM_TEST) $(FUZZ_SLCAN)
