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

# make test: the VM's kernel and base initramfs are prepared by the VM
# test itself (run-in-vm.sh prepares before every boot; about 10 CPU s on a
# fresh clone, 0.6 s when cached): it starts first and ends long before the
# suite, so the preparation fills cores the runner leaves idle instead of
# lengthening the build before it. `make vm-prepare` fills the cache alone.
