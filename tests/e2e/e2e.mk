# tests/e2e/: the CAN interface end to end (host-sim, feederctl, python-can,
# SocketCAN in the test VM), and tests/protocol/ (included here, so the top
# Makefile needs one line: include tests/e2e/e2e.mk, after the firmware,
# host-sim and CAN fragments).
#
#   test_feederctl.sh        host-sim on slcan-tcp driven by feederctl
#   test_recipes.sh          the recipes over CAN: saved, listed, selected while running, bad input
#   test_backup_restore.sh   backup of a configured node restored onto a fresh one; bad files refused
#   test_can_pacing.py       the bridge paces SLCAN at the bus's bit rate: floods, Stop into a saturated bus
#   test_feederctl_upload.sh the block transfer: feederctl upload into host-sim's
#                            scratch target, the bytes checked
#   test_flash.sh            feederctl flash/info/rollback into host-sim's
#                            image slots, every refusal (tests/e2e/mkupdate.py)
#   test_python_can_e2e.py   the same through python-can 4 + the DBC (canmatrix)
#   test_closed_loop_e2e.sh  SetSpeed over slcan-tcp: the true part (host-sim --json) against feederctl status --json
#   test_bus.sh              the link as a bus: a monitor and commands on two connections, --nodes N
#   test_commission.sh       feederctl commission on test plants, open loop after it
#   test_commission_speed.sh feederctl calibrate-speed on the speed plants, SetSpeed after it
#   test_commission_damped.sh feederctl commission on a plant of damping 0.30
#   test-socketcan-vm.sh     one VM boot: host-sim on vcan0, cansend/candump and
#                            feederctl --can socketcan:vcan0 (static binaries);
#                            make test runs its checks in test-slcan-vm.sh's boot
#   test-slcan-vm.sh         one VM boot: slcand/slcan0 on a serial port wired to the
#                            QEMU STM32 image's USART1 and slcan1 to host-sim --can
#                            slcan-pty; cansend/candump and feederctl through the
#                            kernel's SLCAN line discipline
#
# Debian packages: python3-can, python3-canmatrix; for the VM those of
# tests/vm/README.md (qemu-system-x86, busybox-static, can-utils).

include tests/protocol/protocol.mk

# Static builds for the VM (no libraries there). glibc warns that
# getaddrinfo (slcan-tcp, unused in the VM) would need the shared NSS
# libraries at run time: the only warning, and it does not apply.
E2E_STATIC := $(HOST)/static
E2E_HOST_SIM_STATIC := $(E2E_STATIC)/host-sim
E2E_FEEDERCTL_STATIC := $(E2E_STATIC)/feederctl
$(E2E_HOST_SIM_STATIC): $(HOSTSIM_MAIN_OBJ) $(FEEDERCTL_LIB) $(SIM_LIBS) $(CANPORT_LIB)
	@mkdir -p $(@D)
	$(HOST_CC) -static $(LINK_INPUTS) $(MODEL_LDLIBS) -Wl,--no-warnings -o $@
$(E2E_FEEDERCTL_STATIC): $(FEEDERCTL_OBJ) $(FEEDERCTL_LIBS)
	@mkdir -p $(@D)
	$(HOST_CC) -static $(LINK_INPUTS) $(MODEL_LDLIBS) $(HOST_LDLIBS) -Wl,--no-warnings -o $@

TEST_SCRIPTS += tests/e2e/test_recipes.sh tests/e2e/test_backup_restore.sh tests/e2e/test_feederctl.sh tests/e2e/test_feederctl_sweep.sh tests/e2e/test_feederctl_upload.sh tests/e2e/test_flash.sh \
                tests/e2e/test_can_pacing.py tests/e2e/test_python_can_e2e.py
# (test-socketcan-vm.sh's checks, tests/e2e/socketcan-vm-steps.sh, run in
# test-slcan-vm.sh's VM boot: one boot of the test VM for both)
# SocketCAN all the way to the image (the image under qemu-system-arm,
# host-sim, one VM boot; needs $(QNP2_ELF), built by test-programs). The
# suite's longest test: its flash of 1.0.1 into slot B, 7 581 frames through
# the VM's serial line into QEMU's USART, took 250 to 300 s at a load of 10
# to 15 (about 180 bytes of image per second), the rest about a minute.
TEST_SCRIPTS += tests/e2e/test-slcan-vm.sh
# SetSpeed over CAN, host-sim --can --json against feederctl status --json (~4 s)
TEST_SCRIPTS += tests/e2e/test_closed_loop_e2e.sh
# host-sim's link as a bus: two hosts at once, --nodes 3 and two at one id (~11 s, mostly waiting)
TEST_SCRIPTS += tests/e2e/test_bus.sh
# feederctl commission on the 260 and 400 Hz plants; calibrate-speed on the
# three plants of tests/params/plants-speed/ (each about a minute of real
# time, mostly waiting: make test runs them beside the rest)
TEST_SCRIPTS += tests/e2e/test_commission.sh tests/e2e/test_commission_speed.sh
# a plant of first-mode damping 0.30 commissioned over CAN (~15 s real time, ~2 s CPU)
TEST_SCRIPTS += tests/e2e/test_commission_damped.sh
# all five plants of tests/params/plants/, and the speed plants, in parallel
.PHONY: test-commission-all
test-commission-all: $(HOST_SIM) $(FEEDERCTL) $(FEEDER_MODEL)
	tests/e2e/test_commission.sh 260hz-heavy-damped 280hz-heavy-weak 300hz-lightly-damped 360hz-stiff-strong \
		400hz-light-stiff & pid=$$!; tests/e2e/test_commission_speed.sh; rc=$$?; wait $$pid && exit $$rc
# make bench: the time to commission (tests/bench/bench-commission.sh; here, after
# host-sim.mk, for the tools' names)
.PHONY: bench-commission
bench-commission: $(HOST_SIM) $(FEEDERCTL)
	tests/bench/bench-commission.sh
BENCH_TARGETS += bench-commission
test-programs: $(HOST_SIM) $(FEEDERCTL) $(E2E_HOST_SIM_STATIC) $(E2E_FEEDERCTL_STATIC)
# The QEMU board's variant the tests flash, built once before the tests
# start, by the board's own rules into its own directory (so two tests
# never build one side by side): version N+1 (test-slcan-vm.sh's flash over
# slcan0). A script run alone builds it itself. (The image that never
# confirms, test_qemu_boot.py's hung trial, is qemu-wdg's.)
.PHONY: qemu-v101
# (1.0.1: its update file only, which is all the test flashes: not the
# bootloader, the factory and hex files of make firmware)
qemu-v101: $(QEMU_IMAGES)
	+@$(MAKE) --no-print-directory BOARD=qemu-netduinoplus2 FW_OUT=$(BUILD)/qemu-v101 VERSION=1.0.1 \
	  $(BUILD)/qemu-v101/feeder.update >/dev/null
test-programs: qemu-v101
