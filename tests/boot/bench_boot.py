#!/usr/bin/python3
"""bench_boot.py - the bootloaders' figures for `make bench`:

  - each board's boot.elf: flash (its sector's 16 KiB budget) and RAM, from
    the section table (as boards/check-budget.sh counts);
  - the time to verify a slot: boot_image_inspect() of the stm32f405-feeder
    bootloader on the factory slot A image (header checks and the CRC-32 of
    the whole body), its instructions counted under Unicorn (Cortex-M4, as
    boards/bench-cm4/run_bench.py), and the time at 168 MHz at one
    instruction per cycle (a lower bound: the flash's wait states and the
    bitwise CRC's taken branches add to it);
  - the signature check before a start: the same bootloader's
    image_signature_ok() over that image with the key of its own key block
    (SHA-512 of the signed bytes and the Ed25519 verification), the bytes
    that ship (-Os, LTO).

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


def emulator(boot):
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
    cs = Cs(CS_ARCH_ARM, CS_MODE_THUMB | CS_MODE_MCLASS)
    cache, count = {}, [0]

    def on_block(uc_, address, size, _):
        n = cache.get((address, size))
        if n is None:
            n = cache[(address, size)] = sum(1 for _ in cs.disasm(bytes(uc_.mem_read(address, size)), address))
        count[0] += n
    uc.hook_add(UC_HOOK_BLOCK, on_block)
    return uc, symbols, count


def call(uc, symbols, count, fn, args, stack_args=()):
    sp = RAM + RAM_SIZE - 64
    uc.mem_write(sp, b"".join(struct.pack("<I", a) for a in stack_args))
    for reg, v in zip((UC_ARM_REG_R0, UC_ARM_REG_R1, UC_ARM_REG_R2, UC_ARM_REG_R3), args):
        uc.reg_write(reg, v)
    uc.reg_write(UC_ARM_REG_SP, sp)
    uc.reg_write(UC_ARM_REG_LR, STOP | 1)
    count[0] = 0
    uc.emu_start(symbols[fn] | 1, STOP)
    return count[0], uc.reg_read(UC_ARM_REG_R0)


def inspect_count(boot, image, slot_addr, slot_size, board):
    uc, symbols, count = emulator(boot)
    uc.mem_write(slot_addr, b"\xff" * slot_size)
    uc.mem_write(slot_addr, image)
    out = RAM + 0x100
    # (slot_mem, slot_size, slot, board_id, slot_addr, min_counter, out)
    n, _ = call(uc, symbols, count, "boot_image_inspect", (slot_addr, slot_size, 0, board), (slot_addr, 0, out))
    state = struct.unpack("<I", uc.mem_read(out, 4))[0]
    # the check before a start: image_signature_ok(read_mem, image, length, the key block's key)
    length = struct.unpack("<I", image[28:32])[0]
    m, ok = call(uc, symbols, count, "image_signature_ok",
                 (symbols["read_mem"] | 1, slot_addr, length, symbols["__boot_key"] + 8))
    return n, state, m, ok


def main():
    build = sys.argv[1] if len(sys.argv) > 1 else "build"
    for board in ("stm32f405-feeder", "qemu-netduinoplus2"):
        path = os.path.join(build, board, "boot.elf")
        flash, ram = sizes(path)
        print(f"bootloader {board}: flash {flash} bytes ({flash * 100 / BUDGET:.1f} % of its 16 KiB sector), "
              f"RAM {ram} bytes (stack included)")
    d = os.path.join(build, "stm32f405-feeder")
    image = open(os.path.join(d, "feeder-factory.bin"), "rb").read()
    n, state, m, ok = inspect_count(os.path.join(d, "boot.elf"), image, 0x08020000, 128 << 10, 1)
    if state != 4:
        sys.exit(f"bench_boot: boot_image_inspect gave state {state}, not CONFIRMED (4)")
    if ok & 0xFF != 1:
        sys.exit("bench_boot: the bootloader refused its own build's signature")
    print(f"slot verify (boot_image_inspect, stm32f405-feeder bootloader, Unicorn Cortex-M4): a {len(image)}-byte "
          f"image, {n} instructions = {n / len(image):.1f} per byte, {n / 168e3:.1f} ms at 168 MHz and 1 IPC "
          f"(a lower bound); both slots at every boot after the clock set-up, and the chosen one again before "
          f"the jump, on the 16 MHz HSI: {n / 16e3:.0f} ms")
    print(f"signature check before a start (image_signature_ok, the same bootloader, its key block): the "
          f"{len(image)}-byte image, {m} instructions, {m / 168e3:.1f} ms at 168 MHz, {m / 16e3:.0f} ms on the "
          f"16 MHz HSI (1 IPC, lower bounds); accepted")


if __name__ == "__main__":
    main()
