# tests/crypto/: the signature verifier (firmware/base/sha512.c,
# firmware/base/ed25519.c) proven against independent implementations,
# OpenSSL and libsodium. Included by the top-level Makefile after the
# boards (it uses ARM_CC).
#
#   test_sha512         cmocka: FIPS 180-4 / NIST vectors, OpenSSL's SHA-512
#                       for every length 0..1000, split updates
#   test_ed25519        cmocka: RFC 8032 7.1's vectors (reproduced by OpenSSL
#                       and libsodium), every single-bit flip, S >= L,
#                       non-canonical and small-order points, mixed-order
#                       keys: libsodium's verdict on each
#   test_ed25519_field  cmocka, white box: the field and scalar arithmetic
#                       against OpenSSL's BIGNUM where the carries fold twice
#   crypto_soak         random keys and messages signed by OpenSSL and by
#                       libsodium, verified; a mutated copy of each, the
#                       verdict compared with libsodium's. make test:
#                       crypto-soak.sh, CRYPTO_SOAK_TEST cases (default 5000,
#                       seed 1); make crypto-soak (part of make fuzz):
#                       CRYPTO_SOAK_COUNT (100000), CRYPTO_SOAK_SEED
#   fuzz_ed25519        libFuzzer + ASan + UBSan, differential against
#                       libsodium (fuzz-ed25519.sh: 10 s in make test; make
#                       fuzz-ed25519 FUZZ_SECONDS=N, part of make fuzz)
#   bench-crypto        make bench: the modules' Thumb-2 size at -Os, the
#                       Cortex-M4 instruction count (Unicorn) of hashing and
#                       verifying a 48 KiB image, the stack depth
#
# The firmware's modules are compiled here with root-relative includes
# (-I.), host and ARM alike. Debian packages: libssl-dev, libsodium-dev,
# openssl, libcmocka-dev, clang, libclang-rt-14-dev, gcc-arm-none-eabi,
# python3-unicorn, python3-capstone, python3-pyelftools.

CRYPTO_SRC := firmware/base/sha512.c firmware/base/ed25519.c
CRYPTO_HDR := firmware/base/sha512.h firmware/base/ed25519.h
CRYPTO_OUT := $(HOST)/crypto
# (the tests' own objects without -g: TEST_DEBUG, the top-level Makefile)
CRYPTO_HOST_CFLAGS := -std=c11 -D_POSIX_C_SOURCE=200809L -O2 $(TEST_DEBUG) $(WARN) -I. -MMD -MP
# the modules as the firmware compiles them for the host (freestanding):
# host-sim's objects themselves, built once (the Makefile's host rule; the
# same flags but the generated-header path and the version, which these
# two do not read)
CRYPTO_HOST_OBJ := $(CRYPTO_SRC:%.c=$(HOST)/obj/%.o)

$(CRYPTO_OUT)/obj/tests/%.o: tests/%.c
	@mkdir -p $(@D)
	$(HOST_CC) $(CRYPTO_HOST_CFLAGS) -Wno-missing-prototypes -c $< -o $@

CRYPTO_TEST_SHA := $(CRYPTO_OUT)/test_sha512
$(CRYPTO_TEST_SHA): $(CRYPTO_OUT)/obj/tests/crypto/test_sha512.o $(HOST)/obj/firmware/base/sha512.o
	$(HOST_CC) $^ -lcmocka -lcrypto -o $@
TEST_PROGRAMS += $(CRYPTO_TEST_SHA)

CRYPTO_TEST_ED := $(CRYPTO_OUT)/test_ed25519
$(CRYPTO_TEST_ED): $(CRYPTO_OUT)/obj/tests/crypto/test_ed25519.o $(CRYPTO_HOST_OBJ)
	$(HOST_CC) $^ -lcmocka -lcrypto -lsodium -o $@

# (ed25519.c is included by the test itself, its static functions tested)
CRYPTO_TEST_FIELD := $(CRYPTO_OUT)/test_ed25519_field
$(CRYPTO_TEST_FIELD): $(CRYPTO_OUT)/obj/tests/crypto/test_ed25519_field.o $(HOST)/obj/firmware/base/sha512.o
	$(HOST_CC) $^ -lcmocka -lcrypto -lsodium -o $@
TEST_PROGRAMS += $(CRYPTO_TEST_ED) $(CRYPTO_TEST_FIELD)

# the random soak: a short deterministic run in make test, the full count
# in make crypto-soak (part of make fuzz)
CRYPTO_SOAK := $(CRYPTO_OUT)/crypto_soak
CRYPTO_SOAK_COUNT ?= 100000
CRYPTO_SOAK_SEED ?= 1
$(CRYPTO_SOAK): $(CRYPTO_OUT)/obj/tests/crypto/crypto_soak.o $(CRYPTO_HOST_OBJ)
	$(HOST_CC) $^ -lcrypto -lsodium -o $@

.PHONY: crypto-soak
crypto-soak: $(CRYPTO_SOAK)
	$(CRYPTO_SOAK) --count $(CRYPTO_SOAK_COUNT) --seed $(CRYPTO_SOAK_SEED)
FUZZ_TARGETS += crypto-soak
fuzz: crypto-soak
TEST_SCRIPTS += tests/crypto/crypto-soak.sh
test-programs: $(CRYPTO_SOAK)

# libFuzzer, differential against libsodium (clang)
FUZZ_CC ?= clang
FUZZ_SECONDS ?= 300
FUZZ_ED25519 := $(HOST)/fuzz/fuzz_ed25519
FUZZ_ED25519_SRC := tests/crypto/fuzz_ed25519.c $(CRYPTO_SRC)
# (its objects: tests/tests.mk's FUZZ_OBJ rule, shared with the other fuzzers)
$(FUZZ_ED25519): $(FUZZ_ED25519_SRC:%.c=$(FUZZ_OBJ)/%.o)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_LDFLAGS) $^ -lsodium -lcrypto -o $@

.PHONY: fuzz-ed25519
fuzz-ed25519: $(FUZZ_ED25519)
	tests/crypto/fuzz-ed25519.sh --seconds $(FUZZ_SECONDS)
FUZZ_TARGETS += fuzz-ed25519
fuzz: fuzz-ed25519
TEST_SCRIPTS += tests/crypto/fuzz-ed25519.sh
test-programs: $(FUZZ_ED25519)

# ---- make bench: the Cortex-M4 figures (tests/crypto/bench_crypto.py) ----
# The modules at -Os, as the bootloader compiles its code (boards/stm32f4/
# family.mk's BOOT_OPT without -flto: per-object sizes and stack frames).
CRYPTO_ARM_OUT := $(BUILD)/crypto-cm4
CRYPTO_ARM_CFLAGS := $(ARM_CORTEX_M4) -std=c11 -ffreestanding $(WARN) -Wsign-conversion -Os -g -I. \
                     -ffunction-sections -fdata-sections -fstack-usage -fcallgraph-info=su -MMD -MP
CRYPTO_ARM_OBJ := $(CRYPTO_SRC:%.c=$(CRYPTO_ARM_OUT)/obj/%.o)
CRYPTO_BENCH_OBJ := $(CRYPTO_ARM_OUT)/obj/tests/crypto/bench_crypto_cm4.o \
                    $(CRYPTO_ARM_OUT)/obj/boards/stm32f4/libc_mem.o
CRYPTO_BENCH_ELF := $(CRYPTO_ARM_OUT)/bench-crypto.elf

$(CRYPTO_ARM_OUT)/obj/boards/stm32f4/libc_mem.o: CRYPTO_ARM_CFLAGS += -fno-tree-loop-distribute-patterns
$(CRYPTO_ARM_OUT)/obj/%.o: %.c
	@mkdir -p $(@D)
	$(ARM_CC) $(CRYPTO_ARM_CFLAGS) -c $< -o $@

# No start-up: the runner calls the entry points directly (as bench-cm4).
$(CRYPTO_BENCH_ELF): $(CRYPTO_ARM_OBJ) $(CRYPTO_BENCH_OBJ) boards/bench-cm4/link.ld
	$(ARM_CC) $(ARM_CORTEX_M4) -nostartfiles -nostdlib -Wl,--gc-sections -Tboards/bench-cm4/link.ld \
	    -Wl,--undefined=bench_sha512 -Wl,--undefined=bench_verify_image -Wl,--undefined=bench_verify \
	    $(CRYPTO_ARM_OBJ) $(CRYPTO_BENCH_OBJ) -lgcc -o $@

.PHONY: bench-crypto
bench-crypto: $(CRYPTO_BENCH_ELF)
	/usr/bin/python3 tests/crypto/bench_crypto.py $(CRYPTO_BENCH_ELF) $(CRYPTO_ARM_OBJ)
BENCH_TARGETS += bench-crypto
