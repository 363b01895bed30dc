# tests/analysis/: static analysis as a gate (make analyze; make test runs it).
#
#   make analyze   the firmware's layers (tests/analysis/layers.py: the
#                  include and link graphs, their circles and forbidden
#                  edges), cppcheck, clang-tidy, gcc -fanalyzer (both ARM
#                  boards), the worst-case stack depth per board
#                  image and per bootloader against its budget, Frama-C EVA
#                  on the tick path, every C file formatted as
#                  .clang-format says; prints
#                  per tool the files, findings, baselined and new ones, and
#                  fails on any finding not in tests/analysis/baseline.txt
#                  (EVA: tests/analysis/eva-alarms.txt).
#
# The -fanalyzer builds double as the stack-usage builds: the same flags as
# the board images but without -flto (under which -fstack-usage writes
# nothing), with -fstack-usage -fcallgraph-info=su, into
# $(BUILD)/analyze/<target>/; each object's diagnostics go to <object>.log,
# which tests/analysis/analyze.py reads (so a rebuilt-from-cache object still
# reports its findings). -Werror is dropped there: the findings are counted
# and gated by the baseline instead of stopping the build.

AN := $(BUILD)/analyze
AN_NOWERROR = $(filter-out -Werror -MMD -MP,$(1))

# (No host build of the firmware under -fanalyzer: every source of it is
# analysed in the ARM boards' build below, the code that ships; the host
# one found nothing those did not and cost ~12 CPU s of every make test.)

# ---- the ARM boards: board sources + firmware, without LTO, with the
# family's flags (boards/stm32f4/family.mk) at the tick's optimisation ----
# $(call an_board,P): the objects of board P (prefix) into $(AN)/<board>/;
# the portable firmware's once, in the first board's directory: every board
# compiles it with the family's flags and the same generated coefficients
# (firmware.mk's one rule), so its diagnostics, stack sizes and call graph
# are the same for each
AN_FW_BOARD := $(firstword $(STM32F4_BOARDS))
define an_board
AN_$(1)_SRC := $$($(1)_BOARD_SRC) $$(FIRMWARE_SRC)
AN_$(1)_OBJ := $$($(1)_BOARD_SRC:%.c=$$(AN)/$$($(1))/obj/%.o) $$(FIRMWARE_SRC:%.c=$$(AN)/$$($(AN_FW_BOARD))/obj/%.o)
AN_$(1)_CFLAGS := $$(call AN_NOWERROR,$$($(1)_CFLAGS)) $$(filter-out -flto,$$(FW_OPT)) -fstack-usage \
                  -fcallgraph-info=su -fanalyzer
$$(AN)/$$($(1))/obj/%.o: %.c $$($(1)_GEN)
	@mkdir -p $$(@D)
	$$(ARM_CC) $$(AN_$(1)_CFLAGS) $$(filter-out -fno-lto,$$(call stm32f4_nolto,$$<)) $$($(1)_CPPFLAGS) -c $$< -o $$@ \
	  2> $$@.log || { cat $$@.log >&2; exit 1; }
endef
$(foreach b,$(STM32F4_BOARDS),$(eval $(call an_board,$(b))))

# ---- the bootloaders: their sources with the bootloader's flags, without
# LTO, for the stack gate's call graphs (the signature check's 2 KiB in
# the bootloader's 4 KiB stack) ----
define an_boot
AN_$(1)_BOOT_OBJ := $$($(1)_BOOT_SRC:%.c=$$(AN)/$$($(1))/boot-obj/%.o)
$$(AN)/$$($(1))/boot-obj/%.o: %.c $$($(1)_OUT)/key/boot_key_gen.h
	@mkdir -p $$(@D)
	$$(ARM_CC) $$(call AN_NOWERROR,$$(filter-out -flto,$$(BOOT_CFLAGS))) -fcallgraph-info=su \
	  $$(filter-out -fno-lto,$$(call stm32f4_nolto,$$<)) $$($(1)_BOOT_CPPFLAGS) -c $$< -o $$@
endef
$(foreach b,$(STM32F4_BOARDS),$(eval $(call an_boot,$(b))))

AN_OBJS := $(foreach b,$(STM32F4_BOARDS),$(AN_$(b)_OBJ) $(AN_$(b)_BOOT_OBJ))

# What analyze.py analyses and with which flags: from the fragments that
# build them, so the lists can not drift from the real builds.
export AN_DIR := $(AN)
export AN_HOST_GEN := $(HOST)/gen
# the bootloaders' and host-sim's key headers (generated: mkimage.mk)
export AN_HOST_KEY := $(HOST)/key
export AN_FW_SRC := $(FIRMWARE_LIB_SRC)
export AN_FW_MAIN := firmware/main.c
# (with the image format, which on the host only the HALs link)
export AN_HOSTSIM_SRC := $(HOSTSIM_SRC) host-sim/main.c host-sim/scenario_run.c host-sim/scenario_expect.c \
                         host-sim/can_run.c host-sim/run_report.c host-sim/can_bridge.c host-sim/scratch_sink.c \
                         $(FEEDERCTL_MAIN_SRC) $(FEEDERCTL_SRC) $(filter-out $(FIRMWARE_LIB_SRC),$(FW_BOOT_COMMON_SRC)) \
                         $(TWIN_LIB_SRC) $(TWIN_DIR)/twin_main.c
export AN_MODEL_SRC := $(MODEL_SRC) $(FEEDER_MODEL_SRC)
export AN_CAN_SRC := $(CAN_SRC)
# the boards with their bootloaders (the firmware's modules the bootloader
# links, transfer.c and update_writer.c, are analysed with the firmware)
export AN_F405_BOARD_SRC := $(sort $(F405_BOARD_SRC) $(filter-out $(FIRMWARE_LIB_SRC),$(F405_BOOT_SRC)))
export AN_F405_INC := $(F405_CPPFLAGS) -I$(F405_OUT)/key
export AN_QNP2_BOARD_SRC := $(sort $(QNP2_BOARD_SRC) $(filter-out $(FIRMWARE_LIB_SRC),$(QNP2_BOOT_SRC)))
export AN_QNP2_INC := $(QNP2_CPPFLAGS) -I$(QNP2_OUT)/key
export AN_HOST_FLAGS := -std=c11 -D_POSIX_C_SOURCE=200809L
export AN_CAN_FLAGS := -std=c11 -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE -D_XOPEN_SOURCE=700
export AN_ARM_FLAGS := -std=c11 -ffreestanding
export AN_F405_OBJS := $(AN_F405_OBJ)
export AN_QNP2_OBJS := $(AN_QNP2_OBJ)
export AN_F405_LD := $(firstword $(F405_LDSCRIPTS))
export AN_QNP2_LD := $(firstword $(QNP2_LDSCRIPTS))
export AN_F405_BOOT_OBJS := $(AN_F405_BOOT_OBJ)
export AN_QNP2_BOOT_OBJS := $(AN_QNP2_BOOT_OBJ)
export AN_F405_BOOT_LD := $(firstword $(F405_BOOT_LDSCRIPTS))
export AN_QNP2_BOOT_LD := $(firstword $(QNP2_BOOT_LDSCRIPTS))

# the link graph's objects: the firmware as the host builds it (the
# bootloader's core too), whose symbols (nm) say who calls whom
AN_LINK_OBJ := $(sort $(FIRMWARE_LIB_SRC:%.c=$(HOST)/obj/%.o) $(FW_BOOT_COMMON_SRC:%.c=$(HOST)/obj/%.o) \
                 $(FW_BOOT_CORE_SRC:%.c=$(HOST)/obj/%.o))
$(AN_LINK_OBJ): $(FW_HOST_GEN)
export AN_LINK_OBJS := $(AN_LINK_OBJ)

AN_SHARED_INPUTS := $(AN_LINK_OBJ) $(FW_HOST_GEN) \
                    $(foreach b,$(STM32F4_BOARDS),$($(b)_GEN) $($(b)_OUT)/key/boot_key_gen.h) $(HOST)/key/boot_key_gen.h
AN_INPUTS := $(AN_OBJS) $(AN_SHARED_INPUTS)
# The -fanalyzer/stack builds (~26 CPU s cold) only where those tools run:
# a plain `make analyze` builds them; make test's gates each run `make
# analyze --only ...`, and only gate-static's tools read them, so it builds
# them inside the suite (filling the cores its runner leaves idle) instead
# of the build before it; no two gates build the same objects.
AN_WANTS_OBJS := $(if $(filter --files,$(ANALYZE_FLAGS)),,$(if $(filter --only,$(ANALYZE_FLAGS)),$(if $(or $(findstring fanalyzer,$(ANALYZE_FLAGS)),$(findstring stack,$(ANALYZE_FLAGS))),1),1))

.PHONY: analyze analyze-inputs analyze-shared-inputs
analyze-inputs: $(AN_INPUTS)
analyze-shared-inputs: $(AN_SHARED_INPUTS)
# ANALYZE_FLAGS=--suggest: each new finding also as a baseline line.
# AN_PYTHON: the interpreter (run-analysis.sh: Debian's, as make test's
# runner; python3 on the PATH may be a version manager's shim, half a CPU
# second a call)
AN_PYTHON ?= python3
analyze: $(if $(AN_WANTS_OBJS),analyze-inputs,analyze-shared-inputs)
	$(AN_PYTHON) tests/analysis/analyze.py $(ANALYZE_FLAGS)

# make test: the gate (run-analysis.sh calls make analyze) as four tests that
# run side by side, each on one core (clang-tidy in two shards; EVA; the
# rest), and its self-test (a planted defect the gate must name).
TEST_SCRIPTS += $(addprefix tests/analysis/gate-,static.sh eva.sh tidy-1.sh tidy-2.sh) \
                tests/analysis/test-planted.sh
test-programs: analyze-shared-inputs
