# tests/: unit and regression tests (cmocka), CLI and end-to-end scripts.
#
# Every C test is one program tests/<kind>/test_<name>.c linked with the
# libraries it names below; `make test` builds them all and runs each.

TEST_CFLAGS := -std=c11 -D_XOPEN_SOURCE=700 -O2 -g $(WARN) -Wno-missing-prototypes -MMD -MP
TEST_BIN := $(HOST)/tests

$(HOST)/obj/tests/%.o: tests/%.c
	@mkdir -p $(@D)
	$(HOST_CC) $(TEST_CFLAGS) -c $< -o $@

# model tests
MODEL_TESTS := unit/test_modeshape unit/test_beam unit/test_transport unit/test_params regression/test_paper
MODEL_TEST_BINS := $(MODEL_TESTS:%=$(TEST_BIN)/%)
$(MODEL_TEST_BINS): $(TEST_BIN)/%: $(HOST)/obj/tests/%.o $(MODEL_LIB)
	@mkdir -p $(@D)
	$(HOST_CC) $^ -lcmocka -lquadmath $(MODEL_LDLIBS) -o $@

TEST_PROGRAMS += $(MODEL_TEST_BINS)
TEST_SCRIPTS += tests/cli/test_feeder_model.sh

.PHONY: test test-programs
test-programs: $(TEST_PROGRAMS) $(HOST_TOOLS)

# Runs every test program and script, counts the results, fails if any did.
test: test-programs
	@pass=0; fail=0; failed=""; \
	for t in $(TEST_PROGRAMS) $(TEST_SCRIPTS); do \
	  echo "== $$t"; \
	  if $$t; then pass=$$((pass+1)); else fail=$$((fail+1)); failed="$$failed $$t"; fi; \
	done; \
	echo; echo "$$pass passed, $$fail failed"; \
	if [ $$fail -ne 0 ]; then echo "failed:$$failed"; exit 1; fi
