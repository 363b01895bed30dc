# tests/boards/boards-tests.mk - host unit tests of the STM32F4 board drivers
# (boards/stm32f4/, boards/stm32f405-feeder/): the register-level code
# QEMU can not run, built with the host gcc against fake register blocks.
#
# The driver sources are compiled for the host with -DSTM32F4_HOST_TEST,
# which turns their register accesses (reg.h: reg_rd/reg_wr) into calls the
# test program implements on its fake peripherals. Binaries go to
# build/host/tests/boards/ and are appended to TEST_PROGRAMS; `make test`
# runs them. Included from boards/boards.mk (guarded against a second
# include).

ifndef BOARDS_TESTS_MK
BOARDS_TESTS_MK := 1

BT_BIN := $(HOST)/tests/boards
BT_OBJ := $(HOST)/tests/boards/obj
BT_CPPFLAGS := -DSTM32F4_HOST_TEST -I.
# Drivers: the host's strict flags. Tests: the same, less -Wmissing-prototypes
# (the fake register hooks and the test cases need no header).
BT_DRV_CFLAGS := -std=c11 -D_XOPEN_SOURCE=700 -O2 $(TEST_DEBUG) $(WARN) -MMD -MP
BT_TEST_CFLAGS := $(BT_DRV_CFLAGS) -Wno-missing-prototypes

$(BT_OBJ)/boards/%.o: boards/%.c
	@mkdir -p $(@D)
	$(HOST_CC) $(BT_DRV_CFLAGS) $(BT_CPPFLAGS) -c $< -o $@

$(BT_OBJ)/tests/boards/%.o: tests/boards/%.c
	@mkdir -p $(@D)
	$(HOST_CC) $(BT_TEST_CFLAGS) $(BT_CPPFLAGS) -c $< -o $@

# test name -> the driver sources it links
BT_COMMON := boards/stm32f4
BT_FEEDER := boards/stm32f405-feeder
BT_SRC_test_stm32f405_can_timing := $(BT_FEEDER)/bxcan_timing.c $(BT_FEEDER)/bxcan_filter.c
BT_SRC_test_stm32f405_can_driver := $(BT_FEEDER)/bxcan.c $(BT_FEEDER)/bxcan_timing.c \
                                    $(BT_FEEDER)/bxcan_filter.c $(BT_COMMON)/poll.c
BT_SRC_test_stm32f405_pwm := $(BT_FEEDER)/tick/bridge_pwm.c $(BT_FEEDER)/adc_inj.c
BT_SRC_test_stm32f405_iwdg := $(BT_COMMON)/iwdg.c $(BT_COMMON)/poll.c
BT_SRC_test_stm32f405_flash := $(BT_COMMON)/flash.c $(BT_COMMON)/poll.c
BT_SRC_test_stm32f405_core := $(BT_COMMON)/clock.c $(BT_COMMON)/reset_cause.c $(BT_COMMON)/poll.c

BT_SRC_test_udivmod64 := $(BT_COMMON)/udivmod64.c
BT_TESTS := test_stm32f405_can_timing test_stm32f405_can_driver test_stm32f405_pwm \
            test_stm32f405_iwdg test_stm32f405_flash test_stm32f405_core test_udivmod64
BT_PROGRAMS := $(BT_TESTS:%=$(BT_BIN)/%)

define bt_test_rule
$(BT_BIN)/$(1): $(BT_OBJ)/tests/boards/$(1).o $(BT_SRC_$(1):%.c=$(BT_OBJ)/%.o)
	@mkdir -p $$(@D)
	$$(HOST_CC) $$^ -lcmocka -o $$@
endef
$(foreach t,$(BT_TESTS),$(eval $(call bt_test_rule,$(t))))

TEST_PROGRAMS += $(BT_PROGRAMS)
# the board image's flash/RAM/heap/float budgets, and that the check bites
TEST_SCRIPTS += tests/boards/test-budgets.sh

.PHONY: test-boards
test-boards: $(BT_PROGRAMS)
	@pass=0; fail=0; for t in $(BT_PROGRAMS); do \
	  if $$t; then pass=$$((pass+1)); else fail=$$((fail+1)); fi; done; \
	echo "boards: $$pass passed, $$fail failed"; [ $$fail -eq 0 ]

endif
