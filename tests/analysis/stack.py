#!/usr/bin/env python3
"""stack.py - worst-case stack depth of a board image or a bootloader
(BOARD-boot: the signature check's 2 KiB in its 4 KiB stack), from GCC's call
graphs (-fcallgraph-info=su: one .ci per object, each function's own frame
in its node) of a build without LTO.

  stack.py BOARD LINKER_SCRIPT OBJ...      (the .ci next to each .o)

Roots: Reset_Handler (which calls main) and every interrupt handler the
board defines. The worst case of the image is thread mode's worst path plus,
for each interrupt priority level above it, the deepest handler at that
level plus its exception frame (8 words; +4 bytes for the stack's 8-byte
alignment): handlers of one level do not preempt each other, a more urgent
level can preempt a less urgent one once. The fault handlers reset the MSP
to the top of the stack and never return (boards/stm32f4/fault.c),
so they are roots of their own, checked alone.

Budget: the linker script's STACK_SIZE, minus the MPU guard at its bottom
(no access: STACK_GUARD, startup.c) and a margin of 1/8 for what the graph
can not see (the compiler's own helper calls from libgcc, which keep to
their leaf frames).

Fails (exit 1) on: a path over the budget, recursion, an indirect call the
table below does not resolve, a function called whose frame is unknown
(not in any object: a missing library function), a dynamic frame. Prints
the figures.
"""
import os
import re
import sys

# Indirect calls the graph can not follow, resolved by hand: caller ->
# the functions it may call through a pointer: the callbacks the
# composition root (firmware/app.c) registers with the lower modules, and
# the tick's (hal_tick_start: control_tick, from tick_start, and nothing
# else). A pointer not listed here is a finding.
INDIRECT = {
    "ADC_IRQHandler": ["control_tick"],      # stm32f405-feeder/hal_tick.c tick_fn
    "TIM2_IRQHandler": ["control_tick"],     # qemu-netduinoplus2/hal_tick.c tick_fn
    "SysTick_Handler": [],                   # qemu: time base only, no callback
    # The block transfer's sinks and its may-write predicate
    # (firmware/proto/transfer.c calls what firmware/app.c registered): in
    # the board images the coefficient set's (coeff_store.c) and the
    # firmware update's (update.c; host-sim's scratch sink is host only),
    # and app.c's transfer_may_write. Every function of transfer.c that
    # calls through them may reach any of them (conservative: the worst path
    # counts each).
    **{fn: ["firmware/store/coeff_store.c:sink_begin", "firmware/store/coeff_store.c:sink_write",
            "firmware/store/coeff_store.c:sink_commit", "firmware/store/coeff_store.c:sink_abort",
            "firmware/app/update.c:sink_begin", "firmware/app/update.c:sink_write",
            "firmware/app/update.c:sink_commit", "firmware/app/update.c:sink_abort",
            "firmware/app.c:transfer_may_write"]
       for fn in ("transfer_begin", "transfer_data", "transfer_end", "transfer_abort", "transfer_poll",
                  "transfer_reset", "firmware/proto/transfer.c:finish", "firmware/proto/transfer.c:flush",
                  "firmware/proto/transfer.c:drive_idle")},
    # The update writer's flash (firmware/boot/common/update_writer.c calls
    # the upd_flash it was given): in the application, update.c's.
    **{fn: ["firmware/app/update.c:w_erase", "firmware/app/update.c:w_program", "firmware/app/update.c:w_read",
            "firmware/app/update.c:w_header_ok"]
       for fn in ("upd_write", "upd_commit", "firmware/boot/common/update_writer.c:program_word",
                  "firmware/boot/common/update_writer.c:verify", "firmware/boot/common/update_writer.c:rb_read",
                  "firmware/boot/common/update_writer.c:first_block")},
    # The signature check's reader: the writer's read-back, or mapped memory.
    **{fn: ["firmware/boot/common/update_writer.c:rb_read", "firmware/boot/common/image_sig.c:read_mem"]
       for fn in ("image_signature_ok", "firmware/boot/common/image_sig.c:feed")},
    # The configuration's hooks (firmware/store/config.c calls what app.c
    # registered: config_hooks).
    **{fn: ["limits_valid", "sup_config_allowed", "firmware/app.c:config_applied"]
       for fn in ("cfg_apply", "cfg_set", "cfg_init", "firmware/store/config.c:check")},
    # The supervisor's hook (firmware/app/supervisor.c calls what app.c
    # registered: supervisor_hooks).
    **{fn: ["resonance_guard_cHz"]
       for fn in ("sup_guard_limit", "sup_config_allowed", "sup_set_drive", "sup_enable",
                  "firmware/app/supervisor.c:validate_now", "firmware/app/supervisor.c:validate",
                  "firmware/app/supervisor.c:near_resonance")},
    # The digital inputs' consumer (firmware/app/io.c calls the io_edge_fn
    # registered with io_set_consumer at INIT): none registered yet; the
    # track control's and gate counting's function goes here when it lands.
    "io_poll": [],
}

# The bootloaders' indirect calls (BOOT boards below: these replace
# INDIRECT, whose sinks are the application's): the one transfer sink,
# boot_core.c's image sink (registered by boot_init); the update writer's
# flash, boot_main.c's slot functions and boot_core.c's header_ok (set by
# sink_begin); the signature check's reader as above.
BOOT_SINK = ["firmware/boot/core/boot_core.c:sink_begin", "firmware/boot/core/boot_core.c:sink_write",
             "firmware/boot/core/boot_core.c:sink_commit", "firmware/boot/core/boot_core.c:sink_abort"]
BOOT_INDIRECT = {
    # no may-write predicate registered (transfer_set_may_write): none called
    "firmware/proto/transfer.c:drive_idle": [],
    **{fn: BOOT_SINK for fn in ("transfer_begin", "transfer_data", "transfer_end", "transfer_abort", "transfer_poll",
                                "transfer_reset", "firmware/proto/transfer.c:finish",
                                "firmware/proto/transfer.c:flush")},
    **{fn: ["firmware/boot/common/update_writer.c:rb_read", "firmware/boot/common/image_sig.c:read_mem"]
       for fn in ("image_signature_ok", "firmware/boot/common/image_sig.c:feed")},
}


def boot_indirect(main_c):
    """The bootloader's table for the board whose boot_main.c is main_c:
    its slot functions behind upd_flash (and boot_core.c's program_word,
    which programs the state words through them) and the boot_board hooks
    boot_main fills in (boot_early, boot_main, boot_prepare_run call them)."""
    slots = [main_c + ":f_erase", main_c + ":f_program", main_c + ":f_read",
             "firmware/boot/core/boot_core.c:header_ok"]
    return {
        **{fn: slots for fn in ("upd_write", "upd_commit", "firmware/boot/common/update_writer.c:first_block",
                                "firmware/boot/common/update_writer.c:verify",
                                "firmware/boot/common/update_writer.c:rb_read",
                                "firmware/boot/common/update_writer.c:program_word",
                                "firmware/boot/core/boot_core.c:program_word")},
    }


# libgcc's integer helpers (division, 64-bit shifts): leaf functions with
# small frames; taken at this many bytes each.
LIBGCC = {"__aeabi_uldivmod": 32, "__aeabi_ldivmod": 32, "__udivmoddi4": 48, "__aeabi_llsl": 0,
          "__aeabi_llsr": 0, "__aeabi_lasr": 0, "__aeabi_uidiv": 0, "__aeabi_idiv": 0,
          "__aeabi_uidivmod": 8, "__aeabi_idivmod": 8, "__aeabi_lmul": 0, "__clzsi2": 0,
          "__ctzsi2": 0}

# Interrupt handlers per board and where their priority is defined (header,
# macro): the level each one runs at. Lower number = more urgent.
BOARDS = {
    "stm32f405-feeder": {
        "header": "boards/stm32f405-feeder/board_config.h",
        # the security counter's record (sec_counter_flash): the board's flash
        "indirect": {fn: ["boards/stm32f4/counter_flash.c:c_read", "boards/stm32f4/counter_flash.c:c_program"]
                     for fn in ("firmware/boot/common/sec_counter.c:scan", "sec_counter_raise")},
        "irqs": {"ADC_IRQHandler": "FEEDER_PRIO_TICK", "CAN1_TX_IRQHandler": "FEEDER_PRIO_CAN",
                 "CAN1_RX0_IRQHandler": "FEEDER_PRIO_CAN", "CAN1_SCE_IRQHandler": "FEEDER_PRIO_CAN"},
    },
    "qemu-netduinoplus2": {
        "header": "boards/qemu-netduinoplus2/qemu_board.h",
        "indirect": {fn: ["boards/qemu-netduinoplus2/counter_ram.c:c_read",
                          "boards/qemu-netduinoplus2/counter_ram.c:c_program"]
                     for fn in ("firmware/boot/common/sec_counter.c:scan", "sec_counter_raise")},
        "irqs": {"TIM2_IRQHandler": "QEMU_PRIO_TICK", "SysTick_Handler": "QEMU_PRIO_TICK",
                 "USART1_IRQHandler": "QEMU_PRIO_USART"},
    },
    # the bootloaders (tests/analysis/analysis.mk's an_boot objects): the
    # same interrupts but the tick's, their own indirect calls
    "stm32f405-feeder-boot": {
        "header": "boards/stm32f405-feeder/board_config.h",
        "boot": True,
        "indirect": {
            **boot_indirect("boards/stm32f405-feeder/boot/boot_main.c"),
            **{fn: ["boards/stm32f4/counter_flash.c:c_read", "boards/stm32f4/counter_flash.c:c_program"]
               for fn in ("firmware/boot/common/sec_counter.c:scan", "sec_counter_raise")},
            # boot_board's hooks (boot_main.c: kick, watchdog_start, reset,
            # start; no idle, no quiesce)
            **{fn: ["hal_watchdog_kick", "boards/stm32f405-feeder/boot/boot_main.c:watchdog_for_image",
                    "boards/stm32f405-feeder/boot/boot_main.c:reset", "boot_cm4_start"]
               for fn in ("boot_early", "boot_main", "boot_prepare_run")},
        },
        "irqs": {"CAN1_TX_IRQHandler": "FEEDER_PRIO_CAN", "CAN1_RX0_IRQHandler": "FEEDER_PRIO_CAN",
                 "CAN1_SCE_IRQHandler": "FEEDER_PRIO_CAN"},
    },
    "qemu-netduinoplus2-boot": {
        "header": "boards/qemu-netduinoplus2/qemu_board.h",
        "boot": True,
        "indirect": {
            **boot_indirect("boards/qemu-netduinoplus2/boot/boot_main.c"),
            **{fn: ["boards/qemu-netduinoplus2/counter_ram.c:c_read",
                    "boards/qemu-netduinoplus2/counter_ram.c:c_program"]
               for fn in ("firmware/boot/common/sec_counter.c:scan", "sec_counter_raise")},
            **{fn: ["boards/qemu-netduinoplus2/boot/boot_main.c:" + h
                    for h in ("no_watchdog", "watchdog_for_image", "idle", "quiesce", "reset")] + ["boot_cm4_start"]
               for fn in ("boot_early", "boot_main", "boot_prepare_run")},
        },
        # SysTick keeps its reset priority (0, the most urgent): the window's
        # wake-up, an empty handler
        "irqs": {"SysTick_Handler": "QEMU_PRIO_TICK", "USART1_IRQHandler": "QEMU_PRIO_USART"},
    },
}
FAULT_ROOTS = ["stm32f4_fault_handler"]   # entered from the naked *_Handler stubs
FRAME = 32 + 4
GUARD = 256
MARGIN_DIV = 8

NODE = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')


def load(objs, indirect):
    frames, kinds, edges = {}, {}, {}
    for o in objs:
        ci = os.path.splitext(o)[0] + ".ci"
        local, out = {}, []
        with open(ci) as f:
            for line in f:
                m = NODE.search(line)
                if m:
                    parts = m.group(2).split("\\n")
                    if len(parts) >= 3:
                        b = re.match(r"(\d+) bytes \(([^)]*)\)", parts[2])
                        local[m.group(1)] = (int(b.group(1)), b.group(2))
                    continue
                m = EDGE.search(line)
                if m:
                    out.append((m.group(1), m.group(2)))
        for name, (size, kind) in local.items():
            frames[name] = size
            kinds[name] = kind
            edges.setdefault(name, set())
        for a, b in out:
            edges.setdefault(a, set()).add(b)
    for a, bs in edges.items():
        if a in indirect and "__indirect_call" in bs:
            bs.discard("__indirect_call")
            bs.update(indirect[a])
    return frames, kinds, edges


def worst(root, frames, kinds, edges, problems):
    memo = {}

    def go(fn, path):
        if fn in path:
            problems.append("recursion: " + " -> ".join(path + [fn]))
            return 0, [fn]
        if fn in memo:
            return memo[fn]
        if fn == "__indirect_call":
            problems.append("unresolved indirect call in " + path[-1])
            return 0, [fn]
        if fn not in frames:
            if fn in LIBGCC:
                return LIBGCC[fn], [fn]
            problems.append("unknown frame: %s (called from %s)" % (fn, path[-1] if path else "nothing: a root"))
            return 0, [fn]
        if kinds[fn] != "static":
            problems.append("%s frame in %s" % (kinds[fn], fn))
        best, bpath = 0, []
        for g in sorted(edges.get(fn, ())):
            d, p = go(g, path + [fn])
            if d > best:
                best, bpath = d, p
        memo[fn] = (frames[fn] + best, [fn] + bpath)
        return memo[fn]

    return go(root, [])


def main(argv):
    board, ld, objs = argv[1], argv[2], argv[3:]
    cfg = BOARDS[board]
    with open(ld) as f:
        m = re.search(r"STACK_SIZE\s*=\s*(\d+)\s*([Kk]?)", f.read())
    stack = int(m.group(1)) * (1024 if m.group(2) else 1)
    budget = stack - GUARD - stack // MARGIN_DIV
    with open(cfg["header"]) as f:
        hdr = f.read()
    prio = {}
    for irq, macro in cfg["irqs"].items():
        pm = re.search(r"#define\s+%s\s+(\d+)u?" % macro, hdr)
        prio[irq] = int(pm.group(1))
    frames, kinds, edges = load(objs, {**(BOOT_INDIRECT if cfg.get("boot") else INDIRECT), **cfg.get("indirect", {})})
    problems = []
    main_d, main_p = worst("Reset_Handler", frames, kinds, edges, problems)
    print("stack %s: STACK_SIZE %d B, budget %d B (minus %d B guard, 1/%d margin)"
          % (board, stack, budget, GUARD, MARGIN_DIV))
    print("  thread (Reset_Handler -> main): %d B  %s" % (main_d, " > ".join(main_p)))
    levels = {}
    for irq in sorted(cfg["irqs"]):
        if irq not in frames:
            problems.append("handler %s not in the image's objects" % irq)
            continue
        d, p = worst(irq, frames, kinds, edges, problems)
        print("  %-22s prio %d: %d B  %s" % (irq, prio[irq], d, " > ".join(p)))
        if d > levels.get(prio[irq], (0, ""))[0]:
            levels[prio[irq]] = (d, irq)
    total = main_d + sum(d + FRAME for d, _ in levels.values())
    print("  worst case: thread %d + %s = %d B of %d B budget"
          % (main_d, " + ".join("%s %d+%d" % (n, d, FRAME) for _, (d, n) in sorted(levels.items(), reverse=True)),
             total, budget))
    for root in FAULT_ROOTS:
        if root not in frames:
            problems.append("root %s not in the image's objects" % root)
            continue
        d, p = worst(root, frames, kinds, edges, problems)
        print("  fault path %s (fresh stack): %d B  %s" % (root, d, " > ".join(p)))
        if d > budget:
            problems.append("fault path %s: %d B over the budget %d B" % (root, d, budget))
    if total > budget:
        problems.append("worst case %d B over the budget %d B" % (total, budget))
    for p in sorted(set(problems)):
        print("  FINDING: " + p)
    print("stack %s: %d finding(s)" % (board, len(set(problems))))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
