#!/usr/bin/python3
"""bench_boot.py - the bootloaders' figures for `make bench`:

  - each board's boot.elf: flash (its sector's 16 KiB budget) and RAM, from
    the section table (as boards/check-budget.sh counts);
  - the time to verify a slot: boot_image_inspect() of the stm32f405-feeder
    bootloader on the factory slot A image (header checks and the CRC-32 of
    the whole body), its instructions counted under Unicorn (Cortex-M4, as
    boards/bench-cm4/run_bench.py), and the time at 168 MHz at one
    instruction per cycle (a lower bound: the flash's wait states and the
    bitwise CRC's taken branches add to it).

Usage: bench_boot.py BUILD_DIR (build/)"""
import os
import struct
import sys

from capstone import CS_ARCH_ARM, CS_MODE_MCLASS, CS_MODE_THUMB, Cs
from elftools.elf.elffile import ELFFile
from unicorn import UC_ARCH_ARM, UC_HOOK_BLOCK, UC_MODE_THUMB, Uc
from unicorn.arm_const import (UC_ARM_REG_LR, UC_ARM_REG_R0, UC_ARM_REG_R1, UC_ARM_REG_R2, UC_ARM_REG_R3,
                               UC_ARM_REG_SP, UC_CPU_ARM_CORTEX_M4)

FLASH, FLASH_SIZE = 0x08000000, 1 << 20
RAM, RAM_SIZE = 0x20000000, 128 << 10
STOP = 0x0FFF0000
BUDGET = 16384


def sizes(path):
    with open(path, "rb") as f:
        elf = ELFFile(f)
        flash = ram = 0
        for s in elf.iter_sections():
            if not s["sh_flags"] & 2:
                continue
            if s["sh_type"] != "SHT_NOBITS":
                flash += s["sh_size"]
            if RAM <= s["sh_addr"] < RAM + RAM_SIZE:
                ram += s["sh_size"]
        return flash, ram


def inspect_count(boot, image, slot_addr, slot_size, board):
    with open(boot, "rb") as f:
        elf = ELFFile(f)
        symbols = {s.name: s["st_value"] for s in elf.get_section_by_name(".symtab").iter_symbols()}
        sections = [(s["sh_addr"], s.data()) for s in elf.iter_sections()
                    if s["sh_flags"] & 2 and s["sh_type"] == "SHT_PROGBITS" and s["sh_size"]]
    uc = Uc(UC_ARCH_ARM, UC_MODE_THUMB)
    uc.ctl_set_cpu_model(UC_CPU_ARM_CORTEX_M4)
    uc.mem_map(FLASH, FLASH_SIZE)
    uc.mem_map(RAM, RAM_SIZE)
    uc.mem_map(STOP & ~0xFFF, 0x1000)
    for addr, data in sections:
        uc.mem_write(addr, data)
    uc.mem_write(slot_addr, b"\xff" * slot_size)
    uc.mem_write(slot_addr, image)
    cs = Cs(CS_ARCH_ARM, CS_MODE_THUMB | CS_MODE_MCLASS)
    cache, count = {}, [0]

    def on_block(uc_, address, size, _):
        n = cache.get((address, size))
        if n is None:
            n = cache[(address, size)] = sum(1 for _ in cs.disasm(bytes(uc_.mem_read(address, size)), address))
        count[0] += n
    uc.hook_add(UC_HOOK_BLOCK, on_block)
    out = RAM + 0x100
    sp = RAM + RAM_SIZE - 64
    uc.mem_write(sp, struct.pack("<II", slot_addr, out))  # arguments 5 and 6
    for reg, v in zip((UC_ARM_REG_R0, UC_ARM_REG_R1, UC_ARM_REG_R2, UC_ARM_REG_R3),
                      (slot_addr, slot_size, 0, board)):
        uc.reg_write(reg, v)
    uc.reg_write(UC_ARM_REG_SP, sp)
    uc.reg_write(UC_ARM_REG_LR, STOP | 1)
    uc.emu_start(symbols["boot_image_inspect"] | 1, STOP)
    state = struct.unpack("<I", uc.mem_read(out, 4))[0]
    return count[0], state


def main():
    build = sys.argv[1] if len(sys.argv) > 1 else "build"
    for board in ("stm32f405-feeder", "qemu-netduinoplus2"):
        path = os.path.join(build, board, "boot.elf")
        flash, ram = sizes(path)
        print(f"bootloader {board}: flash {flash} bytes ({flash * 100 / BUDGET:.1f} % of its 16 KiB sector), "
              f"RAM {ram} bytes (stack included)")
    d = os.path.join(build, "stm32f405-feeder")
    image = open(os.path.join(d, "feeder-factory.bin"), "rb").read()
    n, state = inspect_count(os.path.join(d, "boot.elf"), image, 0x08020000, 128 << 10, 1)
    if state != 4:
        sys.exit(f"bench_boot: boot_image_inspect gave state {state}, not CONFIRMED (4)")
    print(f"slot verify (boot_image_inspect, stm32f405-feeder bootloader, Unicorn Cortex-M4): a {len(image)}-byte "
          f"image, {n} instructions = {n / len(image):.1f} per byte, {n / 168e3:.1f} ms at 168 MHz and 1 IPC "
          f"(a lower bound); both slots at every boot after the clock set-up, and the chosen one again before "
          f"the jump, on the 16 MHz HSI: {n / 16e3:.0f} ms")


if __name__ == "__main__":
    main()
