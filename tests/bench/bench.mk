# make bench: benchmark figures (printed, never asserted).

BENCH_MODEL := $(HOST)/bench/bench_model
$(BENCH_MODEL): $(HOST)/obj/tests/bench/bench_model.o $(MODEL_LIB)
	@mkdir -p $(@D)
	$(HOST_CC) $^ $(MODEL_LDLIBS) -o $@

.PHONY: bench-model
bench-model: $(BENCH_MODEL)
	$(BENCH_MODEL)

BENCH_TARGETS += bench-model

