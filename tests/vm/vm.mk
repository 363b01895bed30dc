# tests/vm/vm.mk - make fragment for the SocketCAN test VM (tests/vm/).
# Include it from the top-level Makefile (paths are relative to the repo
# root):
#     include tests/vm/vm.mk
#
#   make vm-smoke     boot the VM and check cansend -> candump on vcan0
#   make vm-prepare   only download the kernel / build the initramfs cache
#
# Other targets can run their own VM tests with
#     $(VM_RUN) $(VM_FLAGS) --bin build/some_test tests/vm/some-test.sh

# The harness: tests/vm/run-in-vm.sh [--cache DIR] [--bin FILE]...
#              [--file SRC:DEST]... [--timeout S] SCRIPT
VM_RUN := tests/vm/run-in-vm.sh
# Extra run-in-vm.sh options for every VM run, e.g. VM_FLAGS="--cache /tmp/vm".
VM_FLAGS ?=

.PHONY: vm-smoke vm-prepare
vm-smoke:
	tests/vm/test-vcan-smoke.sh $(VM_FLAGS)

vm-prepare:
	$(VM_RUN) $(VM_FLAGS) --prepare

# make test: the VM's kernel and base initramfs prepared with the build (on
# a fresh clone about 10 CPU s, and minutes of wall time under load, which
# the first VM test paid on the suite's critical path); 0.6 s when cached.
# Not fatal here: without them the VM tests fail and say why.
.PHONY: vm-prepare-for-tests
vm-prepare-for-tests:
	@$(VM_RUN) $(VM_FLAGS) --prepare >/dev/null 2>&1 || echo "note: the test VM's cache could not be prepared (the VM tests will say why)"
test-programs: vm-prepare-for-tests
